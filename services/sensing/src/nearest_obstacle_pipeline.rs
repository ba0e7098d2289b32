//! The `nearest_obstacle` pipeline (the default): the chapter-5 perception of
//! [`perceive`] — `d`, `ḋ`, the nearest point and `i_T` for the law of eq.
//! `equ:ch5:navigationLaw3D` — unchanged: the same call with the same inputs, so its
//! outputs (and every chapter-5 recording) are bit for bit those of the sensing process
//! before the pipeline registry existed.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::perceive::{perceive, SensingState};
use crate::pipeline::{FrameInput, Pipeline, PipelineOutput};
use crate::sensing_params::SensingParams;

/// The `[sensing]` table of `kind = "nearest_obstacle"`: no parameters besides `kind`
/// (the pipeline's parameters follow from each vehicle's camera and `i_T`; see
/// [`crate::pipelines::nearest_obstacle_params`]). Any other key is an error.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct NearestObstacleConfig {}

/// The chapter-5 pipeline of one vehicle: [`perceive`] with its state.
#[derive(Debug, Clone)]
pub struct NearestObstaclePipeline {
    params: SensingParams,
    state: SensingState,
}

impl NearestObstaclePipeline {
    /// A pipeline with empty memory; `params` should have passed
    /// [`SensingParams::validate`].
    pub fn new(params: SensingParams) -> Self {
        Self {
            params,
            state: SensingState::default(),
        }
    }

    /// The parameters.
    pub fn params(&self) -> &SensingParams {
        &self.params
    }
}

impl Pipeline for NearestObstaclePipeline {
    fn kind(&self) -> &'static str {
        crate::pipelines::NEAREST_OBSTACLE
    }

    /// [`perceive`] on `input.cloud` (the attitude is not used); no `Obstacles`.
    fn process(&mut self, input: &FrameInput) -> PipelineOutput {
        PipelineOutput {
            perception: perceive(&mut self.state, &self.params, &input.cloud),
            obstacles: None,
        }
    }
}
