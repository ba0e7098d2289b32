//! `aviary-bench`: transport benchmarks of Aviary's bus between real OS processes.
//! The binary re-executes itself as the peer/stage processes (hidden subcommands).

mod hop;
mod iox;
mod lockstep;
mod process;
mod stack;
mod swarm;

use clap::{Parser, Subcommand};

#[derive(Debug, Parser)]
#[command(
    name = "aviary-bench",
    about = "Aviary transport benchmarks: bus hop and lockstep chain, against baselines \
             measured in the same invocation"
)]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Debug, Subcommand)]
enum Cmd {
    /// One-way hop latency (round trip / 2) and streaming throughput between two
    /// processes: Aviary's bus vs bare iceoryx2 vs postcard over a Unix socket, for
    /// the Clock, a 64 KiB and a 1 MiB cloud.
    BusHop(hop::HopArgs),
    /// Per-frame time of the 4-process lockstep chain with trivial algorithms vs the
    /// same number of bare iceoryx2 wake-ups in a ring.
    Lockstep(lockstep::LockstepArgs),
    /// Real-time factor of the default scenario with the whole process group and
    /// recording on, over repeated runs (read back from each run's `/stats`).
    Rtf(stack::RtfArgs),
    /// ch8 swarms of growing size through the whole process group (real-time factor,
    /// per-step split into sim, beacons, fan-out, law, recorder) and the beacon
    /// exchange against a bare iceoryx2 slice publish of the same bytes.
    Swarm(swarm::SwarmArgs),
    /// Sustained MB/s the recorder takes into MCAP (zstd) at growing camera rates,
    /// each run checked for drops (contiguous sequence numbers, scheduled counts).
    Recorder(stack::RecorderArgs),
    #[command(name = "__hop-peer", hide = true)]
    HopPeer(hop::PeerArgs),
    #[command(name = "__stage", hide = true)]
    Stage(lockstep::StageArgs),
}

fn main() {
    let cli = Cli::parse();
    let (name, result) = match &cli.command {
        Cmd::BusHop(a) => ("aviary-bench bus-hop", hop::run(a)),
        Cmd::Lockstep(a) => ("aviary-bench lockstep", lockstep::run(a)),
        Cmd::Rtf(a) => ("aviary-bench rtf", stack::run_rtf(a)),
        Cmd::Recorder(a) => ("aviary-bench recorder", stack::run_recorder(a)),
        Cmd::Swarm(a) => ("aviary-bench swarm", swarm::run(a)),
        Cmd::HopPeer(a) => ("aviary-bench peer", hop::peer(a)),
        Cmd::Stage(a) => ("aviary-bench stage", lockstep::stage(a)),
    };
    if let Err(e) = result {
        eprintln!("{name}: error: {e:#}");
        std::process::exit(1);
    }
}
