//! Bus errors.

use crate::topics::RunName;

/// A bus operation failed.
#[derive(Debug, Clone, thiserror::Error)]
#[non_exhaustive]
pub enum BusError {
    #[error("bus configuration of run `{run}`: {detail}")]
    Config { run: String, detail: String },
    #[error("{op} `{topic}`: {detail}")]
    Port {
        op: &'static str,
        topic: String,
        detail: String,
    },
    #[error(
        "topic `{topic}` admits {slots} publisher(s) and none is free: it can be published \
         only by its owner or by a process the scenario grants it to \
         (`publish = [\"<topic>\"]` in its [[process]] table); attached processes are \
         read-only otherwise"
    )]
    PublisherSlotTaken { topic: String, slots: usize },
    #[error(
        "no topic `{topic}` in this run (is the run live? `aviary topic list` shows its topics)"
    )]
    NoSuchTopic { topic: String },
    #[error("message on `{topic}` is {len} elements, above the topic maximum {max}")]
    TooLarge {
        topic: String,
        len: usize,
        max: usize,
    },
}

impl BusError {
    pub(crate) fn config(run: &RunName, detail: String) -> Self {
        BusError::Config {
            run: run.to_string(),
            detail,
        }
    }

    pub(crate) fn port(op: &'static str, topic: &str, detail: String) -> Self {
        BusError::Port {
            op,
            topic: topic.to_string(),
            detail,
        }
    }
}
