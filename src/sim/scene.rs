//! The rapier2d scene: walls and boxes as fixed colliders, the robot as a kinematic disc,
//! and the geometric queries the simulator needs (lidar rays, overlap tests). The lidar's
//! rays go through [`RayBoxes`], which casts them as rapier does, to the bit, without its
//! general query pipeline; [`Scene::cast_rays_through_rapier`] is that pipeline, kept as
//! the reference the rays are tested against.

use super::geometry::Obstacle;
use super::rays::{Fan, RayBoxes};
use crate::math::Pose2;
use rapier2d::prelude::*;

/// Walls, boxes and the robot in a rapier [`PhysicsWorld`].
pub struct Scene {
    physics: PhysicsWorld,
    ground: RigidBodyHandle,
    robot: RigidBodyHandle,
    robot_radius: f64,
    obstacles: Vec<Obstacle>,
    /// Per obstacle, its collider while it stands.
    colliders: Vec<Option<ColliderHandle>>,
    /// The standing obstacles, for the lidar.
    rays: RayBoxes,
}

impl Scene {
    /// Builds the scene with every obstacle standing and updates rapier's broad phase so
    /// that queries see every collider.
    pub fn new(obstacles: &[Obstacle], robot_radius: f64, robot_pose: Pose2) -> Self {
        let mut physics = PhysicsWorld::new();
        physics.gravity = Vector::ZERO;
        let ground = physics.insert_body(RigidBodyBuilder::fixed());
        let (robot, _) = physics.insert(
            RigidBodyBuilder::kinematic_position_based().pose(to_rapier(&robot_pose)),
            ColliderBuilder::ball(robot_radius as Real),
        );
        let mut scene = Self {
            physics,
            ground,
            robot,
            robot_radius,
            obstacles: obstacles.to_vec(),
            colliders: vec![None; obstacles.len()],
            rays: RayBoxes::default(),
        };
        scene.set_layout(&vec![true; obstacles.len()]);
        scene
    }

    /// Makes exactly the obstacles with `layout[i]` stand (removing or inserting their
    /// colliders), then updates the broad phase.
    pub fn set_layout(&mut self, layout: &[bool]) {
        for (i, (&stands, o)) in layout.iter().zip(&self.obstacles).enumerate() {
            match (stands, self.colliders[i]) {
                (true, None) => {
                    let collider = ColliderBuilder::cuboid(o.half[0] as Real, o.half[1] as Real)
                        .translation(Vector::new(o.center[0] as Real, o.center[1] as Real))
                        .rotation(o.angle as Real);
                    self.colliders[i] =
                        Some(self.physics.insert_collider(collider, Some(self.ground)));
                }
                (false, Some(handle)) => {
                    self.physics.remove_collider(handle);
                    self.colliders[i] = None;
                }
                _ => {}
            }
        }
        self.physics.detect_collisions(&(), &());
        self.rays = RayBoxes::new(&self.obstacles, layout);
    }

    /// Moves the robot's disc to `pose` (its broad-phase entry follows at the next update).
    pub fn set_robot_pose(&mut self, pose: &Pose2) {
        self.physics.bodies[self.robot].set_position(to_rapier(pose), true);
    }

    fn obstacles_only(&self) -> QueryFilter<'_> {
        QueryFilter::default().exclude_rigid_body(self.robot)
    }

    /// Distance along the ray from `origin` at world angle `angle` to the first obstacle,
    /// if one lies within `max_range`. The robot's own disc is never hit.
    pub fn cast_ray(&self, origin: [f64; 2], angle: f64, max_range: f64) -> Option<f64> {
        let fan = Fan {
            origin,
            first: angle,
            step: 1.0,
            count: 1,
            wraps: false,
        };
        self.cast_fan(&fan, max_range).pop().flatten()
    }

    /// [`Scene::cast_ray`] for every ray of `fan`.
    pub fn cast_fan(&self, fan: &Fan, max_range: f64) -> Vec<Option<f64>> {
        self.rays.cast(fan, max_range)
    }

    /// The rays of `fan` cast through rapier's query pipeline: what [`Scene::cast_fan`]
    /// equals bit for bit (tested on every shipped world), and the benchmark's reference.
    pub fn cast_rays_through_rapier(&self, fan: &Fan, max_range: f64) -> Vec<Option<f64>> {
        let pipeline = self
            .physics
            .query_pipeline_with_filter(self.obstacles_only());
        let from = Vector::new(fan.origin[0] as Real, fan.origin[1] as Real);
        (0..fan.count)
            .map(|k| {
                let (s, c) = (fan.first + k as f64 * fan.step).sin_cos();
                let ray = Ray::new(from, Vector::new(c as Real, s as Real));
                pipeline
                    .cast_ray(&ray, max_range as Real, true)
                    .map(|(_, toi)| f64::from(toi))
            })
            .collect()
    }

    /// Whether the robot's disc, placed at `center`, would touch an obstacle.
    pub fn disc_collides(&self, center: [f64; 2]) -> bool {
        let pose = Pose::new(Vector::new(center[0] as Real, center[1] as Real), 0.0);
        let ball = Ball::new(self.robot_radius as Real);
        let pipeline = self
            .physics
            .query_pipeline_with_filter(self.obstacles_only());
        let touching = pipeline.intersect_shape(pose, &ball).next().is_some();
        touching
    }
}

fn to_rapier(pose: &Pose2) -> Pose {
    Pose::new(
        Vector::new(pose.x as Real, pose.y as Real),
        pose.theta as Real,
    )
}
