//! The roles of the process graph (one OS process each).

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
    pub const ALL: [Role; 6] = [
        Role::Sim,
        Role::Sensing,
        Role::Planning,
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
        }
    }

    /// Executable name of the role's process.
    pub fn binary(self) -> &'static str {
        match self {
            Role::Sim => "aviary-sim",
            Role::Sensing => "aviary-sensing",
            Role::Planning => "aviary-planning",
            Role::Control => "aviary-control",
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
