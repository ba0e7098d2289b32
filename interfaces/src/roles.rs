//! The roles of the process graph (one OS process each).

/// Ready-event id of consensus process `g` is `GROUP_ID_BASE + g` (built-in roles
/// use 0–15, custom processes 16–127).
pub const GROUP_ID_BASE: usize = 128;

/// A role process of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[non_exhaustive]
pub enum Role {
    /// Lockstep master: dynamics, world, sensors.
    Sim,
    /// Perception from point clouds.
    Sensing,
    /// Trajectory generation (navigation strategy).
    Planning,
    /// Tracking control → attitude-thrust commands.
    Control,
    /// Multi-agent laws (flocking, coverage): one or more processes, each hosting a
    /// contiguous set of agents (`[consensus] agents_per_process`).
    Consensus,
    /// MCAP recorder.
    Recorder,
    /// Live view (`--view`): serves the run's topics over the Foxglove WebSocket
    /// protocol. An observer, never a lockstep participant: it publishes nothing the
    /// sim waits for.
    View,
}

impl Role {
    /// Every role: the lockstep chain in its order (the order late processes are
    /// blamed in), then the observers.
    pub const ALL: [Role; 7] = [
        Role::Sim,
        Role::Sensing,
        Role::Planning,
        Role::Consensus,
        Role::Control,
        Role::Recorder,
        Role::View,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Role::Sim => "sim",
            Role::Sensing => "sensing",
            Role::Planning => "planning",
            Role::Control => "control",
            Role::Consensus => "consensus",
            Role::Recorder => "recorder",
            Role::View => "view",
        }
    }

    /// Event id of this role's `ready` notification.
    pub fn id(self) -> usize {
        match self {
            Role::Sim => 0,
            Role::Sensing => 1,
            Role::Planning => 2,
            Role::Control => 3,
            Role::Recorder => 4,
            Role::View => 5,
            Role::Consensus => 6,
        }
    }

    /// Executable name of the role's process.
    pub fn binary(self) -> &'static str {
        match self {
            Role::Sim => "aviary-sim",
            Role::Sensing => "aviary-sensing",
            Role::Planning => "aviary-planning",
            Role::Control => "aviary-control",
            Role::Consensus => "aviary-consensus",
            Role::Recorder => "aviary-recorder",
            Role::View => "aviary-view",
        }
    }

    pub fn from_id(id: usize) -> Option<Role> {
        Role::ALL.into_iter().find(|r| r.id() == id)
    }
}

impl std::fmt::Display for Role {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
