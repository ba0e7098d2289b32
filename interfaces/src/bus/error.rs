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
        "topic `{topic}` admits {slots} publisher(s) and none is free: command topics can be \
         published only by the process the scenario grants them to"
    )]
    PublisherSlotTaken { topic: String, slots: usize },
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
