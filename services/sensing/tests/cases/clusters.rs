//! Obstacle clustering: the partition is the connected components of the link graph,
//! deterministic, and splits separate obstacles.

use aviary_interfaces::geometry::Ellipsoid;
use aviary_interfaces::math::Vec3;
use aviary_sensing::{cluster_points, ClusterParams, ClusterParamsError, ObstacleCluster};
use rand::Rng;

use super::ellipsoids::{rng, surface_points};

/// Reference: union–find over all O(n²) pairs, clusters ordered by smallest index.
fn brute_force(points: &[Vec3], params: &ClusterParams) -> Vec<Vec<usize>> {
    let n = points.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(parent: &mut [usize], mut x: usize) -> usize {
        while parent[x] != x {
            x = parent[x];
        }
        x
    }
    let finite = |p: &Vec3| p.iter().all(|x| x.is_finite());
    for i in 0..n {
        for j in i + 1..n {
            if finite(&points[i])
                && finite(&points[j])
                && (points[i] - points[j]).norm() <= params.link_distance
            {
                let (a, b) = (find(&mut parent, i), find(&mut parent, j));
                parent[a.max(b)] = a.min(b);
            }
        }
    }
    let mut groups: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
    for i in (0..n).filter(|&i| finite(&points[i])) {
        let root = find(&mut parent, i);
        groups.entry(root).or_default().push(i);
    }
    let mut out: Vec<Vec<usize>> = groups
        .into_values()
        .filter(|g| g.len() >= params.min_points)
        .collect();
    out.sort_by_key(|g| g[0]);
    out
}

fn indices(clusters: &[ObstacleCluster]) -> Vec<Vec<usize>> {
    clusters.iter().map(|c| c.indices.clone()).collect()
}

#[test]
fn partition_equals_the_connected_components_of_the_link_graph() {
    let mut r = rng(11);
    for case in 0..40u64 {
        let n = r.random_range(1..400);
        let side = r.random_range(0.2..3.0);
        let mut points: Vec<Vec3> = (0..n)
            .map(|_| Vec3::from_fn(|_, _| r.random_range(0.0..side)))
            .collect();
        if case.is_multiple_of(5) {
            points[0] = Vec3::new(f64::NAN, 0.0, 0.0);
        }
        let params = ClusterParams {
            link_distance: r.random_range(0.05..0.4),
            min_points: r.random_range(1..4),
        };
        let fast = cluster_points(&points, &params).expect("valid params");
        assert_eq!(indices(&fast), brute_force(&points, &params), "case {case}");
    }
}

#[test]
fn separate_obstacles_are_separate_clusters_in_index_order() {
    let mut r = rng(12);
    let near =
        Ellipsoid::axis_aligned(Vec3::new(3.0, 0.0, 1.0), Vec3::new(0.5, 0.5, 0.8)).expect("valid");
    let far =
        Ellipsoid::axis_aligned(Vec3::new(3.0, 2.0, 1.0), Vec3::new(0.4, 0.6, 0.3)).expect("valid");
    // Interleave the two obstacles' points, plus two isolated noise returns.
    let a = surface_points(&near, 3000, 0.005, &mut r);
    let b = surface_points(&far, 3000, 0.005, &mut r);
    let mut points = Vec::new();
    points.push(Vec3::new(10.0, 10.0, 10.0));
    for (p, q) in b.iter().zip(&a) {
        points.push(*p);
        points.push(*q);
    }
    points.push(Vec3::new(-10.0, 0.0, 0.0));
    let clusters = cluster_points(&points, &ClusterParams::default()).expect("valid");
    assert_eq!(clusters.len(), 2, "noise returns are dropped (min_points)");
    // First cluster: the one holding index 1 (far obstacle), then index 2 (near).
    assert_eq!(
        clusters[0].indices,
        (0..3000).map(|k| 1 + 2 * k).collect::<Vec<_>>()
    );
    assert_eq!(
        clusters[1].indices,
        (0..3000).map(|k| 2 + 2 * k).collect::<Vec<_>>()
    );
    assert_eq!(clusters[0].gather(&points), b);
}

#[test]
fn the_partition_does_not_depend_on_the_input_order() {
    let mut r = rng(13);
    let points: Vec<Vec3> = (0..500)
        .map(|_| Vec3::from_fn(|_, _| r.random_range(0.0..2.0)))
        .collect();
    let params = ClusterParams {
        link_distance: 0.15,
        min_points: 1,
    };
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.reverse();
    order.rotate_left(137);
    let shuffled: Vec<Vec3> = order.iter().map(|&i| points[i]).collect();
    let mut a: Vec<Vec<usize>> = indices(&cluster_points(&points, &params).expect("valid"));
    let mut b: Vec<Vec<usize>> = cluster_points(&shuffled, &params)
        .expect("valid")
        .iter()
        .map(|c| {
            let mut v: Vec<usize> = c.indices.iter().map(|&i| order[i]).collect();
            v.sort_unstable();
            v
        })
        .collect();
    a.sort();
    b.sort();
    assert_eq!(a, b);
}

#[test]
fn invalid_parameters_name_the_field() {
    let p = [Vec3::zeros()];
    for (params, field) in [
        (
            ClusterParams {
                link_distance: 0.0,
                min_points: 1,
            },
            "link_distance",
        ),
        (
            ClusterParams {
                link_distance: f64::NAN,
                min_points: 1,
            },
            "link_distance",
        ),
        (
            ClusterParams {
                link_distance: 0.2,
                min_points: 0,
            },
            "min_points",
        ),
    ] {
        match cluster_points(&p, &params) {
            Err(ClusterParamsError::Invalid { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{other:?}"),
        }
    }
    assert_eq!(ClusterParams::default().validate(), Ok(()));
    assert_eq!(cluster_points(&[], &ClusterParams::default()), Ok(vec![]));
}
