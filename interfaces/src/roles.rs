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
}

impl Role {
    /// Every role, in lockstep chain order (the order late processes are blamed in).
    pub const ALL: [Role; 5] = [
        Role::Sim,
        Role::Sensing,
        Role::Planning,
        Role::Control,
        Role::Recorder,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Role::Sim => "sim",
            Role::Sensing => "sensing",
            Role::Planning => "planning",
            Role::Control => "control",
            Role::Recorder => "recorder",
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
