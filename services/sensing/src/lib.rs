//! aviary-sensing: perception for the thesis's reactive planners, as pure library code
//! (no IPC). `[sensing] kind` picks the pipeline ([`pipelines`]): `nearest_obstacle`
//! (chapter 5, the default, below) or `ellipsoids` (chapter 4, [`ellipsoids_pipeline`]).
//!
//! From one depth cloud (sensor frame) and the vehicle's pose, velocity and goal, it
//! extracts what the obstacle-avoidance law (eq. `equ:ch5:navigationLaw3D`) needs: the
//! distance `d` to the nearest obstacle, its rate `ḋ`, the nearest point and a safe
//! direction `i_T`, keeping a short world-frame memory so `d` survives the obstacle
//! leaving the camera's field of view while the vehicle flies around it.
//!
//! ```text
//! sensor_cloud        sensor → world transform, range filtering
//! nearest_obstacle    nearest point and d
//! obstacle_memory     voxel memory with horizon and radius
//! distance_rate       ḋ by finite differences (+ filter, restarts)
//! safe_direction      i_T from the silhouette around the goal direction, or override
//! sensing_params      SensingParams + validation
//! perceive            SensingState, CloudInput, Perception, perceive()
//! obstacle_clusters   Euclidean clustering of world points into obstacles (ch. 4)
//! ellipsoid_fit       ellipsoid per obstacle: Li–Griffiths fit, MVEE bound fallback
//! tangent_direction   T_i of eq. equ:ch4:optProblem, random tangent, heading test
//! track_memory        ch. 4: a tracked obstacle's world-frame point memory
//! ellipsoid_perception ch. 4 pipeline: points → tracked ellipsoids, nearest d_i, ḋ_i, T_i, Γ
//! pipeline            the Pipeline trait the sensing process steps per cloud
//! nearest_obstacle_pipeline  `nearest_obstacle`: perceive() behind the trait
//! ellipsoids_config   `[sensing] kind = "ellipsoids"` table: EllipsoidsConfig
//! ellipsoids_pipeline `ellipsoids`: cloud → Obstacles + Perception, heading a(τ)
//! pipelines           the registry behind `[sensing] kind`: check, build
//! ```

#![warn(missing_docs)]
// Units are written in brackets (`[m]`, `[m/s]`), house style; they are not links.
#![allow(rustdoc::broken_intra_doc_links)]

pub mod distance_rate;
pub mod ellipsoid_fit;
pub mod ellipsoid_perception;
pub mod ellipsoids_config;
pub mod ellipsoids_pipeline;
pub mod heading_ray;
pub mod nearest_obstacle;
pub mod nearest_obstacle_pipeline;
pub mod obstacle_clusters;
pub mod obstacle_memory;
pub mod perceive;
pub mod pipeline;
pub mod pipelines;
pub mod safe_direction;
pub mod sensing_node;
pub mod sensing_params;
pub mod sensor_cloud;
pub mod tangent_direction;
mod track_memory;

pub use distance_rate::{DistanceRate, DistanceRateParams};
pub use ellipsoid_fit::{
    fit_ellipsoid, EllipsoidFit, EllipsoidFitError, EllipsoidFitParams, EllipsoidFitParamsError,
    FitMethod, MIN_FIT_POINTS,
};
pub use ellipsoid_perception::{
    EllipsoidPerception, EllipsoidPerceptionOutput, EllipsoidPerceptionParams,
    EllipsoidPerceptionParamsError, NearestEllipsoid, TangentMode, TrackedEllipsoid,
};
pub use ellipsoids_config::{vehicle_seed, EllipsoidsConfig, TangentChoice};
pub use ellipsoids_pipeline::{vehicle_heading, EllipsoidsPipeline};
pub use nearest_obstacle::nearest_point;
pub use nearest_obstacle_pipeline::{NearestObstacleConfig, NearestObstaclePipeline};
pub use obstacle_clusters::{cluster_points, ClusterParams, ClusterParamsError, ObstacleCluster};
pub use obstacle_memory::{MemoryParams, ObstacleMemory};
pub use perceive::{perceive, CloudInput, Perception, SensingState};
pub use pipeline::{perception_message, FrameInput, Pipeline, PipelineOutput};
pub use safe_direction::{goal_direction, safe_direction, SafeDirectionParams};
pub use sensing_node::{SensingNode, SensingOutput};
pub use sensing_params::{SensingParams, SensingParamsError};
pub use sensor_cloud::to_world;
pub use tangent_direction::{
    heading_intersects, random_tangent_direction, tangent_direction, ContactCircle,
    TangentDirection, TangentError,
};
