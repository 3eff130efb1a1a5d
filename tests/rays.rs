//! Issue 29: the lidar's own ray kernel (`sim::rays`) gives rapier's ranges bit for bit
//! — on every shipped world in every layout its scenarios give it, and on random worlds
//! of rotated boxes — so sessions are what rapier's query pipeline made them.

use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};
use spcoslam::math::Pose2;
use spcoslam::sensors::LidarConfig;
use spcoslam::sim::{fan, Obstacle, Scenario, Scene};

/// Casts `lidar`'s fan from `poses` both ways and counts the rays compared.
fn compare(scene: &Scene, poses: &[Pose2], lidar: &LidarConfig, what: &str) -> usize {
    let mut rays = 0;
    for pose in poses {
        let f = fan(pose, lidar);
        let fast = scene.cast_fan(&f, lidar.max_range);
        let rapier = scene.cast_rays_through_rapier(&f, lidar.max_range);
        for (k, (a, b)) in fast.iter().zip(&rapier).enumerate() {
            assert!(
                a.map(f64::to_bits) == b.map(f64::to_bits),
                "{what}: pose {pose:?}, ray {k}: {a:?} against rapier's {b:?}"
            );
        }
        rays += fast.len();
    }
    rays
}

/// `n` poses inside `[lo, hi]` whose robot disc (the scene's) is clear of the standing
/// obstacles.
fn free_poses(scene: &Scene, lo: [f64; 2], hi: [f64; 2], n: usize, seed: u64) -> Vec<Pose2> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut poses = Vec::new();
    while poses.len() < n {
        let x = lo[0] + rng.random::<f64>() * (hi[0] - lo[0]);
        let y = lo[1] + rng.random::<f64>() * (hi[1] - lo[1]);
        if !scene.disc_collides([x, y]) {
            poses.push(Pose2::new(x, y, rng.random::<f64>() * 7.0 - 3.5));
        }
    }
    poses
}

/// Lidars of the shipped kind and two others: a 180° scanner whose end rays lie on the
/// edges, and a short-range one.
fn lidars() -> [LidarConfig; 3] {
    let full = LidarConfig::default();
    let half = LidarConfig {
        beams: 181,
        fov_deg: 180.0,
        max_range: 30.0,
        ..full
    };
    let short = LidarConfig {
        beams: 720,
        max_range: 2.5,
        ..full
    };
    [full, half, short]
}

#[test]
fn the_rays_are_rapiers_on_every_shipped_world_and_layout() {
    let mut rays = 0;
    for entry in std::fs::read_dir("scenarios").unwrap() {
        let path = entry.unwrap().path();
        let scenario = Scenario::load(&path).unwrap();
        let world = &scenario.world;
        let mut scene = Scene::new(&world.obstacles, scenario.robot.radius, world.start);
        for (p, phase) in scenario.phases.iter().enumerate() {
            scene.set_layout(&phase.layout);
            let (lo, hi) = (world.bounds.min, world.bounds.max);
            let poses = free_poses(&scene, lo, hi, 60, p as u64);
            for lidar in lidars().iter().chain([&scenario.lidar]) {
                rays += compare(&scene, &poses, lidar, &path.display().to_string());
            }
        }
    }
    assert!(rays > 100_000, "{rays} rays compared");
}

#[test]
fn the_rays_are_rapiers_on_random_worlds_of_rotated_boxes() {
    let mut rng = ChaCha8Rng::seed_from_u64(29);
    for world in 0..20 {
        let obstacles: Vec<Obstacle> = (0..rng.random_range(1..40))
            .map(|_| Obstacle {
                center: [rng.random::<f64>() * 20.0, rng.random::<f64>() * 20.0],
                half: [
                    0.05 + rng.random::<f64>() * 2.0,
                    0.05 + rng.random::<f64>() * 0.5,
                ],
                angle: rng.random::<f64>() * 7.0 - 3.5,
            })
            .collect();
        let scene = Scene::new(&obstacles, 0.2, Pose2::new(-5.0, -5.0, 0.0));
        let poses = free_poses(&scene, [-2.0, -2.0], [22.0, 22.0], 40, world);
        for lidar in lidars() {
            compare(&scene, &poses, &lidar, &format!("random world {world}"));
        }
    }
}
