//! The typed iceoryx2 bus: open publishers and subscribers by [`Topic<T>`], each paired
//! with a same-named event service so consumers block in a WaitSet instead of polling.
//! One node per process, configured with the run's own prefix and root path so runs
//! (and parallel tests) never see each other.

mod attach;
mod error;
mod probe;
mod process;
mod publisher;
mod slice;
mod subscriber;
mod waiter;

pub use attach::{AttachError, Attached};
pub use error::BusError;
pub use probe::{list_topics, RawSubscriber, TopicInfo};
pub use process::{exit_on_error, ArgsError, ProcessArgs, ProcessContext, StartError};
pub use publisher::Publisher;
pub use slice::{CloudPublisher, CloudSubscriber, SliceData, SlicePublisher, SliceSubscriber};
pub use subscriber::Subscriber;
pub use waiter::{waitset, WaitOutcome, Waiter};

pub use crate::topics::{RUN_ROOT, SHM_DIR};
pub use iceoryx2;
use iceoryx2::prelude::*;

use crate::topics::{Qos, RunName, Topic};

/// The iceoryx2 service flavour used everywhere (inter-process).
pub type Ipc = ipc::Service;
/// An event listener (what a [`Waiter`] blocks on).
pub type Listener = iceoryx2::port::listener::Listener<Ipc>;
/// An event notifier.
pub type Notifier = iceoryx2::port::notifier::Notifier<Ipc>;

/// iceoryx2 configuration of a run: its own prefix (`/dev/shm/aviary_<run>.*`) and root
/// path (`/tmp/aviary/<run>/`), sized defaults.
pub fn run_config(run: &RunName) -> Result<iceoryx2::config::Config, BusError> {
    let mut cfg = iceoryx2::config::Config::default();
    cfg.global.prefix = FileName::new(run.shm_prefix().as_bytes())
        .map_err(|e| BusError::config(run, format!("prefix: {e:?}")))?;
    let root = iceoryx2::prelude::Path::new(run.root_path().as_bytes())
        .map_err(|e| BusError::config(run, format!("root path: {e:?}")))?;
    cfg.global.set_root_path(&root);
    Ok(cfg)
}

/// One process's connection to a run's bus.
pub struct Bus {
    node: Node<Ipc>,
    run: RunName,
}

impl Bus {
    /// Creates this process's node `role` in run `run`.
    pub fn open(run: &RunName, role: &str) -> Result<Bus, BusError> {
        set_log_level_from_env_or(LogLevel::Error);
        let cfg = run_config(run)?;
        let name =
            NodeName::new(role).map_err(|e| BusError::config(run, format!("node name: {e:?}")))?;
        let node = NodeBuilder::new()
            .name(&name)
            .config(&cfg)
            .create::<Ipc>()
            .map_err(|e| BusError::config(run, format!("node `{role}`: {e:?}")))?;
        Ok(Bus {
            node,
            run: run.clone(),
        })
    }

    pub fn run(&self) -> &RunName {
        &self.run
    }

    pub fn node(&self) -> &Node<Ipc> {
        &self.node
    }

    pub(crate) fn service_name(name: &str) -> Result<ServiceName, BusError> {
        ServiceName::new(name).map_err(|e| BusError::port("name", name, format!("{e:?}")))
    }

    pub(crate) fn pubsub<T>(
        &self,
        name: &str,
        qos: &Qos,
    ) -> Result<iceoryx2::service::port_factory::publish_subscribe::PortFactory<Ipc, T, ()>, BusError>
    where
        T: std::fmt::Debug + ZeroCopySend + 'static,
    {
        self.node
            .service_builder(&Self::service_name(name)?)
            .publish_subscribe::<T>()
            .max_publishers(qos.max_publishers)
            .max_subscribers(qos.max_subscribers)
            .subscriber_max_buffer_size(qos.buffer)
            .subscriber_max_borrowed_samples(2)
            .history_size(0)
            .max_nodes(qos.max_nodes)
            .enable_safe_overflow(true)
            .open_or_create()
            .map_err(|e| BusError::port("open service", name, format!("{e:?}")))
    }

    /// The companion event service of topic `name` (same name, event pattern).
    pub fn event_service(
        &self,
        name: &str,
        qos: &Qos,
    ) -> Result<iceoryx2::service::port_factory::event::PortFactory<Ipc>, BusError> {
        self.node
            .service_builder(&Self::service_name(name)?)
            .event()
            .max_notifiers(qos.max_publishers.max(8))
            .max_listeners(qos.max_subscribers.max(16))
            .max_nodes(qos.max_nodes)
            .open_or_create()
            .map_err(|e| BusError::port("open event service", name, format!("{e:?}")))
    }

    /// A listener on a plain event service (`ready`, `start`).
    pub fn listener(&self, name: &str) -> Result<Listener, BusError> {
        self.event_service(name, &control_qos())?
            .listener_builder()
            .create()
            .map_err(|e| BusError::port("create listener", name, format!("{e:?}")))
    }

    /// A notifier on a plain event service (`ready`, `start`).
    pub fn notifier(&self, name: &str) -> Result<Notifier, BusError> {
        self.event_service(name, &control_qos())?
            .notifier_builder()
            .create()
            .map_err(|e| BusError::port("create notifier", name, format!("{e:?}")))
    }

    /// Opens a publisher of `topic`. Fails with [`BusError::PublisherSlotTaken`] when
    /// the topic's publisher slots (one, for command topics) are all taken.
    pub fn publisher<T>(&self, topic: &Topic<T>) -> Result<Publisher<T>, BusError>
    where
        T: crate::msgs::Stamped + std::fmt::Debug + ZeroCopySend + Copy + 'static,
    {
        Publisher::open(self, topic)
    }

    /// Opens a subscriber of `topic` with its listener.
    pub fn subscriber<T>(&self, topic: &Topic<T>) -> Result<Subscriber<T>, BusError>
    where
        T: std::fmt::Debug + ZeroCopySend + Copy + 'static,
    {
        Subscriber::open(self, topic)
    }

    /// Opens the point-cloud publisher of a cloud topic.
    pub fn cloud_publisher(
        &self,
        topic: &Topic<crate::topics::Cloud>,
    ) -> Result<CloudPublisher, BusError> {
        CloudPublisher::open(self, topic)
    }

    /// Opens a point-cloud subscriber.
    pub fn cloud_subscriber(
        &self,
        topic: &Topic<crate::topics::Cloud>,
    ) -> Result<CloudSubscriber, BusError> {
        CloudSubscriber::open(self, topic)
    }

    /// Opens the publisher of a slice topic (a swarm topic, a cloud).
    pub fn slice_publisher<E: SliceData, H: SliceData + crate::msgs::Stamped>(
        &self,
        topic: &Topic<crate::topics::Slice<E, H>>,
    ) -> Result<SlicePublisher<E, H>, BusError> {
        SlicePublisher::open(self, topic)
    }

    /// Opens a subscriber of a slice topic.
    pub fn slice_subscriber<E: SliceData, H: SliceData>(
        &self,
        topic: &Topic<crate::topics::Slice<E, H>>,
    ) -> Result<SliceSubscriber<E, H>, BusError> {
        SliceSubscriber::open(self, topic)
    }
}

/// The control event services (`ready`, `start`): every process of a run notifies
/// `ready` once (built-in roles, up to `MAX_CONSENSUS_PROCESSES` consensus processes,
/// custom processes), so both are sized for all of them.
fn control_qos() -> Qos {
    Qos {
        max_publishers: 16 + crate::scenario::MAX_CONSENSUS_PROCESSES + 112,
        max_subscribers: 16,
        buffer: 8,
        max_nodes: 32 + crate::scenario::MAX_CONSENSUS_PROCESSES + 112,
        max_slice_len: 0,
    }
}

/// Removes every shared-memory file and directory a run can have left behind (after
/// all its processes ended). Returns the number of paths removed.
pub fn remove_run_resources(run: &RunName) -> usize {
    let mut removed = 0;
    let prefix = run.shm_prefix();
    if let Ok(dir) = std::fs::read_dir(SHM_DIR) {
        for entry in dir.flatten() {
            if entry.file_name().to_string_lossy().starts_with(&prefix)
                && std::fs::remove_file(entry.path()).is_ok()
            {
                removed += 1;
            }
        }
    }
    if std::fs::remove_dir_all(run.root_path()).is_ok() {
        removed += 1;
    }
    removed
}

/// Whether some process still holds an iceoryx2 node in run `run`, by iceoryx2's own
/// node monitoring (the node of a killed process reads as dead). A node it cannot
/// judge (no permission, half created) counts as alive: nothing of a run that may be
/// live is ever swept.
pub fn run_has_live_node(run: &RunName) -> bool {
    let Ok(cfg) = run_config(run) else {
        return true;
    };
    let mut alive = false;
    let listed = Node::<Ipc>::list(&cfg, |state| match state {
        NodeState::Dead(_) => CallbackProgression::Continue,
        _ => {
            alive = true;
            CallbackProgression::Stop
        }
    });
    listed.is_err() || alive
}

/// Shared-memory files of a run still present (for leak checks).
pub fn run_shm_files(run: &RunName) -> Vec<String> {
    let prefix = run.shm_prefix();
    std::fs::read_dir(SHM_DIR)
        .map(|dir| {
            dir.flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.starts_with(&prefix))
                .collect()
        })
        .unwrap_or_default()
}
