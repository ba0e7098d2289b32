//! The pure parts of `aviary-bench`: what is sent (the real Aviary message types,
//! filled from a message id so a receiver can check them), the serde mirrors and the
//! length-prefixed frames of the socket baseline, the scenarios that size Aviary's
//! topics, statistics and the report. No IPC here: the transports and the processes
//! live in the binary (`src/main.rs`, `src/hop/`, `src/lockstep/`).

pub mod frame;
pub mod mirror;
pub mod payload;
pub mod report;
pub mod scenario;
pub mod stats;
pub mod swarm_scenario;

/// A transport under test.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Transport {
    /// Aviary's typed bus: `Bus::publisher`/`subscriber`, `CloudPublisher`/
    /// `CloudSubscriber`, companion event notify, `Waiter` (what the services use).
    Aviary,
    /// Bare iceoryx2 pub-sub + event, loaning and writing in place, blocking in
    /// `Listener::timed_wait`: the physical floor of this design.
    Bare,
    /// The same structs serialized with postcard over a Unix domain socket
    /// (length-prefixed frames, blocking reads).
    Socket,
}

impl Transport {
    pub const ALL: [Transport; 3] = [Transport::Aviary, Transport::Bare, Transport::Socket];

    /// Command-line and JSON name.
    pub fn name(self) -> &'static str {
        match self {
            Transport::Aviary => "aviary",
            Transport::Bare => "bare",
            Transport::Socket => "socket",
        }
    }

    /// Table label.
    pub fn label(self) -> &'static str {
        match self {
            Transport::Aviary => "aviary bus",
            Transport::Bare => "bare iceoryx2",
            Transport::Socket => "uds + postcard",
        }
    }
}

/// An unknown transport name.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown transport `{0}` (aviary, bare, socket)")]
pub struct TransportParseError(pub String);

impl std::str::FromStr for Transport {
    type Err = TransportParseError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Transport::ALL
            .into_iter()
            .find(|t| t.name() == s)
            .ok_or_else(|| TransportParseError(s.to_string()))
    }
}

impl std::fmt::Display for Transport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transport_names_round_trip() {
        for t in Transport::ALL {
            assert_eq!(t.name().parse::<Transport>(), Ok(t));
        }
        assert!("zmq".parse::<Transport>().is_err());
    }
}
