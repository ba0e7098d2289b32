//! Bad input is refused with an error naming the field.

use aviary_interfaces::math::{Mat3, Rot3, Vec3};

use crate::world::{
    DepthCamera, DepthCameraError, DepthCameraParams, ObstacleError, ObstacleShape, World,
    WorldError,
};

fn sphere(radius: f64) -> ObstacleShape {
    ObstacleShape::Sphere {
        center: Vec3::zeros(),
        radius,
    }
}

#[test]
fn obstacle_errors_name_the_field() {
    assert_eq!(
        sphere(-1.0).validate(),
        Err(ObstacleError::NotPositive {
            field: "sphere.radius",
            value: -1.0
        })
    );
    assert!(matches!(
        sphere(f64::NAN).validate(),
        Err(ObstacleError::NotFinite {
            field: "sphere.radius",
            ..
        })
    ));
    let bad_box = ObstacleShape::Box {
        center: Vec3::new(0.0, f64::NAN, 0.0),
        half_extents: Vec3::repeat(1.0),
        yaw: 0.0,
    };
    assert!(matches!(
        bad_box.validate(),
        Err(ObstacleError::NotFinite {
            field: "box.center.y",
            ..
        })
    ));
    let flat_box = ObstacleShape::Box {
        center: Vec3::zeros(),
        half_extents: Vec3::new(1.0, 1.0, 0.0),
        yaw: 0.0,
    };
    assert!(matches!(
        flat_box.validate(),
        Err(ObstacleError::NotPositive {
            field: "box.half_extents.z",
            ..
        })
    ));
    let yaw_inf = ObstacleShape::Box {
        center: Vec3::zeros(),
        half_extents: Vec3::repeat(1.0),
        yaw: f64::INFINITY,
    };
    assert!(matches!(
        yaw_inf.validate(),
        Err(ObstacleError::NotFinite {
            field: "box.yaw",
            ..
        })
    ));
    let cyl = ObstacleShape::Cylinder {
        center: Vec3::zeros(),
        radius: 1.0,
        half_height: 0.0,
    };
    assert!(matches!(
        cyl.validate(),
        Err(ObstacleError::NotPositive {
            field: "cylinder.half_height",
            ..
        })
    ));
}

#[test]
fn ellipsoid_errors_name_the_field() {
    let ellipsoid = |center: Vec3, semi_axes: Vec3, rotation: Rot3| ObstacleShape::Ellipsoid {
        center,
        semi_axes,
        rotation,
    };
    let ok = Vec3::new(5.0, 7.0, 2.0);
    let field = |shape: ObstacleShape| match shape.validate() {
        Err(ObstacleError::NotFinite { field, .. })
        | Err(ObstacleError::NotPositive { field, .. })
        | Err(ObstacleError::NotRotation { field }) => field,
        Ok(()) => "ok",
        Err(e) => panic!("unexpected {e}"),
    };
    let r = Rot3::from_euler_angles(0.1, 0.2, 0.3);
    assert_eq!(field(ellipsoid(Vec3::zeros(), ok, r)), "ok");
    assert_eq!(
        field(ellipsoid(Vec3::zeros(), Vec3::new(5.0, 0.0, 2.0), r)),
        "ellipsoid.semi_axes.y"
    );
    assert_eq!(
        field(ellipsoid(Vec3::zeros(), Vec3::new(5.0, 7.0, -2.0), r)),
        "ellipsoid.semi_axes.z"
    );
    assert_eq!(
        field(ellipsoid(Vec3::zeros(), Vec3::new(f64::NAN, 7.0, 2.0), r)),
        "ellipsoid.semi_axes.x"
    );
    assert_eq!(
        field(ellipsoid(Vec3::new(0.0, 0.0, f64::INFINITY), ok, r)),
        "ellipsoid.center.z"
    );
    let nan = Rot3::from_matrix_unchecked(Mat3::from_element(f64::NAN));
    assert_eq!(
        field(ellipsoid(Vec3::zeros(), ok, nan)),
        "ellipsoid.rotation"
    );
    let scaled = Rot3::from_matrix_unchecked(Mat3::identity() * 2.0);
    assert_eq!(
        field(ellipsoid(Vec3::zeros(), ok, scaled)),
        "ellipsoid.rotation"
    );
    let err = World::new(vec![
        sphere(1.0),
        ellipsoid(Vec3::zeros(), Vec3::zeros(), r),
    ])
    .err()
    .map(|e| e.to_string())
    .unwrap_or_default();
    assert!(
        err.contains("obstacles[1]") && err.contains("ellipsoid.semi_axes.x"),
        "{err}"
    );
}

#[test]
fn mesh_errors_name_the_problem() {
    let v = vec![Vec3::zeros(), Vec3::x(), Vec3::y()];
    let mesh = |vertices: Vec<Vec3>, triangles: Vec<[u32; 3]>| ObstacleShape::Mesh {
        vertices,
        triangles,
    };
    assert_eq!(
        mesh(vec![], vec![[0, 1, 2]]).validate(),
        Err(ObstacleError::EmptyVertices)
    );
    assert_eq!(
        mesh(v.clone(), vec![]).validate(),
        Err(ObstacleError::EmptyTriangles)
    );
    assert_eq!(
        mesh(v.clone(), vec![[0, 1, 2], [0, 1, 3]]).validate(),
        Err(ObstacleError::IndexOutOfRange {
            triangle: 1,
            index: 3,
            vertex_count: 3
        })
    );
    assert_eq!(
        mesh(v.clone(), vec![[0, 2, 2]]).validate(),
        Err(ObstacleError::DegenerateTriangle {
            triangle: 0,
            index: 2
        })
    );
    let mut nan = v.clone();
    nan[1].z = f64::NAN;
    assert_eq!(
        mesh(nan, vec![[0, 1, 2]]).validate(),
        Err(ObstacleError::NonFiniteVertex { vertex: 1 })
    );
    assert_eq!(mesh(v, vec![[0, 1, 2]]).validate(), Ok(()));
}

#[test]
fn world_error_names_obstacle_index_and_field() {
    let err = World::new(vec![sphere(1.0), sphere(0.0)]).err();
    assert!(matches!(
        err,
        Some(WorldError::Obstacle {
            index: 1,
            source: ObstacleError::NotPositive {
                field: "sphere.radius",
                ..
            }
        })
    ));
    let text = err.map(|e| e.to_string()).unwrap_or_default();
    assert!(
        text.contains("obstacles[1]") && text.contains("sphere.radius"),
        "{text}"
    );
}

#[test]
fn camera_errors_name_the_field() {
    let field_of = |p: DepthCameraParams| match DepthCamera::new(p) {
        Err(DepthCameraError::Resolution { field, .. })
        | Err(DepthCameraError::Invalid { field, .. }) => field,
        Ok(_) => "ok",
    };
    let d = DepthCameraParams::default();
    assert_eq!(field_of(d), "ok");
    assert_eq!(field_of(DepthCameraParams { width: 0, ..d }), "width");
    assert_eq!(field_of(DepthCameraParams { height: 9000, ..d }), "height");
    assert_eq!(field_of(DepthCameraParams { h_fov: 0.0, ..d }), "h_fov");
    assert_eq!(field_of(DepthCameraParams { v_fov: 3.2, ..d }), "v_fov");
    assert_eq!(
        field_of(DepthCameraParams {
            v_fov: f64::NAN,
            ..d
        }),
        "v_fov"
    );
    assert_eq!(
        field_of(DepthCameraParams {
            range_min: -0.1,
            ..d
        }),
        "range_min"
    );
    assert_eq!(
        field_of(DepthCameraParams {
            range_max: 0.05,
            ..d
        }),
        "range_max"
    );
    assert_eq!(
        field_of(DepthCameraParams {
            range_max: f64::INFINITY,
            ..d
        }),
        "range_max"
    );
    assert_eq!(
        field_of(DepthCameraParams {
            noise_std: f64::NAN,
            ..d
        }),
        "noise_std"
    );
}
