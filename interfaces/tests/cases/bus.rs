//! The typed bus over real iceoryx2 shared memory, in a run namespace of its own.

use std::time::Duration;

use aviary_interfaces::bus::{
    remove_run_resources, run_shm_files, waitset, Bus, BusError, WaitOutcome, Waiter,
};
use aviary_interfaces::msgs::{AttitudeThrust, Header, State};
use aviary_interfaces::scenario::Scenario;
use aviary_interfaces::topics::{RunName, Topics};

fn topics(run: &RunName) -> Topics {
    let text = std::fs::read_to_string(format!(
        "{}/../sim/scenarios/two_vehicles.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .expect("scenario");
    Topics::new(
        run,
        &Scenario::from_toml_str(&text, "two_vehicles").expect("valid"),
    )
}

#[test]
fn publish_wakes_the_subscriber_and_numbers_messages() {
    let run = RunName::new(&format!("itest-bus-{}", std::process::id())).expect("name");
    {
        let t = topics(&run);
        let bus = Bus::open(&run, "test").expect("bus");
        let sub = bus.subscriber(&t.state(1)).expect("sub");
        let mut publisher = bus.publisher(&t.state(1)).expect("pub");
        let ws = waitset().expect("waitset");
        let waiter = Waiter::new(&ws, vec![sub.listener()]).expect("waiter");
        for frame in [0u64, 10, 20] {
            publisher
                .publish(State {
                    header: Header::new(1, frame, frame * 1_000_000, 0),
                    ..Default::default()
                })
                .expect("publish");
        }
        assert_eq!(
            waiter.wait(Duration::from_secs(5)).expect("wait"),
            WaitOutcome::Notified
        );
        let mut got = Vec::new();
        sub.drain(|s| got.push((s.header.frame, s.header.seq)))
            .expect("drain");
        assert_eq!(got, vec![(0, 0), (10, 1), (20, 2)]);
        assert_eq!(
            waiter.wait(Duration::from_millis(50)).expect("wait"),
            WaitOutcome::TimedOut
        );
    }
    remove_run_resources(&run);
    assert!(run_shm_files(&run).is_empty());
}

#[test]
fn a_command_topic_admits_exactly_one_publisher() {
    let run = RunName::new(&format!("itest-cmd-{}", std::process::id())).expect("name");
    {
        let t = topics(&run);
        let bus = Bus::open(&run, "owner").expect("bus");
        let _owner = bus.publisher(&t.command(0)).expect("first publisher");
        let intruder = Bus::open(&run, "intruder").expect("bus");
        match intruder.publisher(&t.command(0)) {
            Err(e @ BusError::PublisherSlotTaken { .. }) => {
                let msg = e.to_string();
                assert!(
                    msg.contains("v0/command") && msg.contains("admits 1 publisher"),
                    "{msg}"
                );
            }
            Err(e) => panic!("wrong error: {e}"),
            Ok(_) => panic!("a second publisher on a command topic was accepted"),
        }
        // Other vehicles' command topics are separate slots.
        let _other: aviary_interfaces::bus::Publisher<AttitudeThrust> = intruder
            .publisher(&t.command(1))
            .expect("vehicle 1 slot is free");
    }
    remove_run_resources(&run);
    assert!(run_shm_files(&run).is_empty());
}

extern "C" fn ignore_signal(_: libc::c_int) {}

/// Issue 12, defect 1 ("a signal that only interrupts a wait is taken for
/// termination"): a signal with a handler, sent to the waiting thread, interrupts its
/// `epoll_wait` with EINTR — as SIGCONT after Ctrl-Z/`fg`, `strace` or a debugger do.
/// The wait resumes and ends at its timeout; only SIGINT/SIGTERM end it as `Terminate`.
#[test]
fn a_signal_that_only_interrupts_a_wait_is_not_taken_for_termination() {
    let run = RunName::new(&format!("itest-eintr-{}", std::process::id())).expect("name");
    {
        let t = topics(&run);
        let bus = Bus::open(&run, "test").expect("bus");
        let sub = bus.subscriber(&t.state(0)).expect("sub");
        let mut publisher = bus.publisher(&t.state(0)).expect("pub");
        let ws = waitset().expect("waitset");
        let waiter = Waiter::new(&ws, vec![sub.listener()]).expect("waiter");
        // SIGUSR1 with a handler and without SA_RESTART (epoll_wait never restarts).
        // SAFETY: a plain sigaction with a handler that does nothing.
        unsafe {
            let mut action: libc::sigaction = std::mem::zeroed();
            action.sa_sigaction = ignore_signal as *const () as usize;
            libc::sigemptyset(&mut action.sa_mask);
            assert_eq!(
                libc::sigaction(libc::SIGUSR1, &action, std::ptr::null_mut()),
                0
            );
        }
        // SAFETY: the id of this thread, valid until the test ends (after the join).
        let waiting = unsafe { libc::pthread_self() } as usize;
        let interrupts = std::thread::spawn(move || {
            let mut delivered = 0;
            for _ in 0..5 {
                std::thread::sleep(Duration::from_millis(40));
                // SAFETY: the waiting thread outlives this one (joined below).
                delivered +=
                    (unsafe { libc::pthread_kill(waiting as libc::pthread_t, libc::SIGUSR1) } == 0)
                        as u32;
            }
            delivered
        });
        let timeout = Duration::from_millis(400);
        let t0 = std::time::Instant::now();
        let outcome = waiter.wait(timeout).expect("wait");
        let waited = t0.elapsed();
        assert_eq!(interrupts.join().expect("signal thread"), 5);
        assert_eq!(outcome, WaitOutcome::TimedOut, "after {waited:?}");
        assert!(waited >= timeout, "the wait ended early: {waited:?}");
        // Still a working wait: a message wakes it.
        publisher.publish(State::default()).expect("publish");
        assert_eq!(
            waiter.wait(Duration::from_secs(5)).expect("wait"),
            WaitOutcome::Notified
        );
    }
    remove_run_resources(&run);
    assert!(run_shm_files(&run).is_empty());
}
