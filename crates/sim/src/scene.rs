//! Builds the Rapier world: fixed hole block, dynamic peg group, kinematic end effector and the
//! six-axis spring-damper coupling that stands for robot + F/T sensor stiffness.
//!
//! Frames: world z is up, the block's top face is z = 0 and the world origin sits on it, below
//! the sensor point: the centre of the layout's bounding box plus `geometry.sensor_x_mm` /
//! `sensor_y_mm` (where the flange axis crosses the layout). The sensor point is the origin of
//! both the end-effector frame and the peg-group body frame, `geometry.tool_length_mm` above
//! the peg roots; moments are read about it and the compliance rotates about it. The coupling
//! acts at its compliance centre, `geometry.compliance_centre_mm` below the sensor point (at it
//! by default); `sensor::raw_wrench` carries its wrench to the sensor point.
//! Rapier runs in SI metres; this module converts from the config's millimetres.

use crate::Real;
use crate::config::{GeometryConfig, PhysicsConfig, SimConfig};
use crate::rapier::prelude::*;

/// Metres per millimetre.
pub const M_PER_MM: f64 = 1e-3;

/// An f64 (the API's and the config's precision) as Rapier's scalar: the identity in the f64
/// build, a rounding in the `f32` one.
#[inline]
#[allow(clippy::unnecessary_cast)] // the identity in the f64 build
pub fn real(x: f64) -> Real {
    x as Real
}

/// Rapier's scalar as an f64 (exact in both builds).
#[inline]
#[allow(clippy::unnecessary_cast)] // the identity in the f64 build
pub fn from_real(x: Real) -> f64 {
    x as f64
}

/// A Rapier vector from f64 components.
#[inline]
pub fn vector(x: f64, y: f64, z: f64) -> Vector {
    Vector::new(real(x), real(y), real(z))
}

/// A Rapier vector's components in f64.
#[inline]
pub fn to_f64(v: Vector) -> [f64; 3] {
    [from_real(v.x), from_real(v.y), from_real(v.z)]
}

/// Handles and constants of a built scene.
#[derive(Debug, Clone)]
pub struct SceneInfo {
    /// The kinematic end effector (robot flange + sensor), carrying no collider.
    pub ee: RigidBodyHandle,
    /// The dynamic peg group.
    pub pegs: RigidBodyHandle,
    /// The fixed hole block.
    pub block: RigidBodyHandle,
    /// The coupling joint between `ee` (body 1) and `pegs` (body 2).
    pub joint: ImpulseJointHandle,
    /// Peg group mass, kg.
    pub mass_kg: f64,
    /// Peg group centre of mass in the body (sensor) frame, m.
    pub local_com_m: [f64; 3],
    /// The coupling's compliance centre below the sensor point along the tool axis, m (the
    /// joint's anchor on both bodies is at (0, 0, −this) in their frames).
    pub compliance_centre_m: f64,
    /// Hole-axis positions (x, y) in the world frame, mm.
    pub hole_centres_mm: Vec<[f64; 2]>,
    /// Number of colliders in the block (cuboids and chamfered walls).
    pub block_colliders: usize,
}

/// The pose of the sensor point when the pegs are aligned with the holes at `depth_mm`.
pub fn aligned_pose(geometry: &GeometryConfig, depth_mm: f64) -> Pose {
    Pose::from_translation(vector(
        0.0,
        0.0,
        (geometry.tool_length_mm + geometry.peg_length_mm - depth_mm) * M_PER_MM,
    ))
}

/// Layout bounding-box centre, mm: the world origin in x and y.
fn layout_centre_mm(g: &GeometryConfig) -> [f64; 2] {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in &g.peg_positions_mm {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0]
}

/// Rapier integration parameters for tight-clearance contact (evidence in `docs/physics.md`).
pub fn integration_parameters(p: &PhysicsConfig) -> IntegrationParameters {
    let length_unit = 0.01;
    let mut ip = IntegrationParameters {
        dt: real(p.dt_s),
        num_solver_iterations: p.solver_iterations,
        length_unit: real(length_unit),
        contact_softness: SpringCoefficients::new(
            real(p.contact_frequency_hz),
            real(p.contact_damping_ratio),
        ),
        static_contact_softness: SpringCoefficients::new(
            real(p.contact_frequency_hz),
            real(p.contact_damping_ratio),
        ),
        // Recycling keeps stale contact points up to 0.05·length_unit: more than the clearance.
        contact_recycling: false,
        num_internal_pgs_iterations: p.pgs_iterations,
        friction_model: FrictionModel::Coulomb,
        ..IntegrationParameters::default()
    };
    ip.normalized_prediction_distance = real(p.prediction_distance_mm * M_PER_MM / length_unit);
    ip.normalized_allowed_linear_error = real(p.allowed_linear_error_mm * M_PER_MM / length_unit);
    ip
}

/// Splits the block (a layer with square holes, plus a floor slab) into few cuboids.
///
/// Grid cells between hole edges, merged into x-strips. Every hole wall is one face of one
/// cuboid, so no seam crosses a surface a peg slides along (seams give ghost contacts). With a
/// chamfer of c mm the cuboids leave holes c wider on each side, and each hole side is one
/// convex wall carrying both its chamfer and its whole wall face (`chamfer_walls_mm`): a peg
/// sliding off the chamfer onto the wall stays on one collider.
/// Returns (centre, half-extents) pairs in mm.
fn block_cuboids_mm(g: &GeometryConfig, holes: &[[f64; 2]]) -> Vec<([f64; 3], [f64; 3])> {
    let h = g.hole_side_mm / 2.0;
    let m = g.block_margin_mm;
    let fold =
        |k: usize, f: fn(f64, f64) -> f64, init: f64| holes.iter().map(|c| c[k]).fold(init, f);
    let (x0, x1) = (
        fold(0, f64::min, f64::INFINITY) - h - m,
        fold(0, f64::max, f64::NEG_INFINITY) + h + m,
    );
    let (y0, y1) = (
        fold(1, f64::min, f64::INFINITY) - h - m,
        fold(1, f64::max, f64::NEG_INFINITY) + h + m,
    );
    let (d, c) = (g.hole_depth_mm, g.chamfer_mm);
    let mut out = layer_cuboids_mm(holes, h + c, [x0, x1, y0, y1], -d, 0.0);
    let t = g.floor_thickness_mm;
    out.push((
        [(x0 + x1) / 2.0, (y0 + y1) / 2.0, -d - t / 2.0],
        [(x1 - x0) / 2.0, (y1 - y0) / 2.0, t / 2.0],
    ));
    out
}

/// The cuboids of one layer z ∈ [z0, z1] of the block `bounds` = [x0, x1, y0, y1] with square
/// holes of half-side `h` at `holes`, mm.
fn layer_cuboids_mm(
    holes: &[[f64; 2]],
    h: f64,
    bounds: [f64; 4],
    z0: f64,
    z1: f64,
) -> Vec<([f64; 3], [f64; 3])> {
    let [x0, x1, y0, y1] = bounds;
    let mut xs = vec![x0, x1];
    let mut ys = vec![y0, y1];
    for c in holes {
        xs.extend([c[0] - h, c[0] + h]);
        ys.extend([c[1] - h, c[1] + h]);
    }
    for v in [&mut xs, &mut ys] {
        v.sort_by(f64::total_cmp);
        v.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    }
    let in_hole = |x: f64, y: f64| {
        holes
            .iter()
            .any(|c| (x - c[0]).abs() < h && (y - c[1]).abs() < h)
    };
    let cuboid = |xa: f64, xb: f64, ya: f64, yb: f64| {
        (
            [(xa + xb) / 2.0, (ya + yb) / 2.0, (z0 + z1) / 2.0],
            [(xb - xa) / 2.0, (yb - ya) / 2.0, (z1 - z0) / 2.0],
        )
    };
    let mut out = vec![];
    for yw in ys.windows(2) {
        let yc = (yw[0] + yw[1]) / 2.0;
        let mut start: Option<f64> = None;
        for xw in xs.windows(2) {
            let solid = !in_hole((xw[0] + xw[1]) / 2.0, yc);
            match (solid, start) {
                (true, None) => start = Some(xw[0]),
                (false, Some(s)) => {
                    out.push(cuboid(s, xw[0], yw[0], yw[1]));
                    start = None;
                }
                _ => {}
            }
        }
        if let Some(s) = start {
            out.push(cuboid(s, x1, yw[0], yw[1]));
        }
    }
    out
}

/// The four walls of each chamfered hole as convex-hull vertex lists, mm: the ring between the
/// hole and the c-wider opening, from the floor up to the 45° chamfer plane, mitred at the
/// corners so neighbouring walls meet without overlap.
fn chamfer_walls_mm(g: &GeometryConfig, holes: &[[f64; 2]]) -> Vec<Vec<[f64; 3]>> {
    let (h, c, d) = (g.hole_side_mm / 2.0, g.chamfer_mm, g.hole_depth_mm);
    let mut out = vec![];
    if c <= 0.0 {
        return out;
    }
    for centre in holes {
        // Wedge on the +x side in hole coordinates, then rotated by k·90° about z.
        let local = [
            [h, -h, -d],
            [h, h, -d],
            [h + c, h + c, -d],
            [h + c, -h - c, -d],
            [h, -h, -c],
            [h, h, -c],
            [h + c, h + c, 0.0],
            [h + c, -h - c, 0.0],
        ];
        for k in 0..4 {
            let (cos, sin) = [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)][k];
            out.push(
                local
                    .iter()
                    .map(|p| {
                        [
                            centre[0] + cos * p[0] - sin * p[1],
                            centre[1] + sin * p[0] + cos * p[1],
                            p[2],
                        ]
                    })
                    .collect(),
            );
        }
    }
    out
}

fn v3_mm(a: [f64; 3]) -> Vector {
    vector(a[0] * M_PER_MM, a[1] * M_PER_MM, a[2] * M_PER_MM)
}

/// Inertia of the peg cuboids about the coupling's compliance centre (the sensor point when
/// `compliance_centre_mm` is 0) along body axes, kg·m² (diagonal only: enough to size the
/// coupling damping).
fn inertia_about_centre(
    g: &GeometryConfig,
    pegs_local_mm: &[[f64; 2]],
    mass_each: f64,
) -> [f64; 3] {
    let (a, l) = (g.peg_side_mm * M_PER_MM, g.peg_length_mm * M_PER_MM);
    // The roots' height above the centre; exactly `tool_length_mm` when the centre is at the
    // sensor point (x − 0.0 is x), so the presets without a centre offset are unchanged.
    let roots_above_centre_mm = g.tool_length_mm - g.compliance_centre_mm;
    let mut i = [0.0; 3];
    for p in pegs_local_mm {
        let (x, y, z) = (
            p[0] * M_PER_MM,
            p[1] * M_PER_MM,
            -(roots_above_centre_mm * M_PER_MM + l / 2.0),
        );
        i[0] += mass_each * ((a * a + l * l) / 12.0 + y * y + z * z);
        i[1] += mass_each * ((a * a + l * l) / 12.0 + x * x + z * z);
        i[2] += mass_each * ((a * a + a * a) / 12.0 + x * x + y * y);
    }
    i
}

/// Inertia of the lumped holder mass about each axis, kg·m²: that of a 20 mm cube, so the
/// extra mass cannot spin freely.
fn holder_inertia(g: &GeometryConfig) -> f64 {
    g.holder_mass_kg * 0.02 * 0.02 / 6.0
}

/// Builds the world with the pegs aligned at `init.initial_depth_mm`, at rest.
pub fn build(config: &SimConfig) -> (PhysicsWorld, SceneInfo) {
    let mut world = empty_world(config);
    let info = build_into(&mut world, config, InteractionGroups::all());
    (world, info)
}

/// A world with the config's gravity and integration parameters and nothing in it.
pub fn empty_world(config: &SimConfig) -> PhysicsWorld {
    let mut world = PhysicsWorld::new();
    world.gravity = vector(0.0, 0.0, -config.physics.gravity_m_s2);
    world.integration_parameters = integration_parameters(&config.physics);
    world
}

/// Inserts one cell (block, peg group, robot flange and their coupling) into `world`, its
/// colliders in `groups`: several cells can share one world, each colliding only with itself
/// (the shared-world probe of `docs/physics.md`). The world's gravity and integration
/// parameters are the caller's.
pub fn build_into(
    world: &mut PhysicsWorld,
    config: &SimConfig,
    groups: InteractionGroups,
) -> SceneInfo {
    let g = &config.geometry;
    let p = &config.physics;

    // The world origin (x, y) is the sensor point: the flange axis crosses the layout there.
    let bbox = layout_centre_mm(g);
    let centre = [bbox[0] + g.sensor_x_mm, bbox[1] + g.sensor_y_mm];
    let holes: Vec<[f64; 2]> = g
        .peg_positions_mm
        .iter()
        .map(|q| [q[0] - centre[0], q[1] - centre[1]])
        .collect();

    let block = world.insert_body(RigidBodyBuilder::fixed());
    let cuboids = block_cuboids_mm(g, &holes);
    let wedges = chamfer_walls_mm(g, &holes);
    let shapes = cuboids
        .iter()
        .map(|(c, he)| {
            ColliderBuilder::cuboid(
                real(he[0] * M_PER_MM),
                real(he[1] * M_PER_MM),
                real(he[2] * M_PER_MM),
            )
            .translation(v3_mm(*c))
        })
        .chain(wedges.iter().map(|w| {
            let pts: Vec<Vector> = w.iter().map(|p| v3_mm(*p)).collect();
            ColliderBuilder::convex_hull(&pts).expect("a chamfered wall is a non-degenerate solid")
        }));
    for col in shapes {
        let col = col
            .friction(real(p.friction))
            .friction_combine_rule(CoefficientCombineRule::Min)
            .collision_groups(groups);
        world.insert_collider(col, Some(block));
    }

    let start = aligned_pose(g, config.init.initial_depth_mm);
    let pegs = world.insert_body(
        RigidBodyBuilder::dynamic()
            .pose(start)
            // Kinematic bodies do not wake joint-attached bodies (rapier #287).
            .can_sleep(false)
            // A pre-loaded peg that breaks free snaps across the clearance at ~0.3 m/s: more than
            // the prediction distance per step. Soft CCD predicts contacts along its velocity.
            .soft_ccd_prediction(real(p.soft_ccd_mm * M_PER_MM)),
    );
    let hs = g.peg_side_mm / 2.0;
    let peg_volume_m3 = (g.peg_side_mm * g.peg_side_mm * g.peg_length_mm) * 1e-9;
    let mass_each = peg_volume_m3 * g.peg_density_kg_m3;
    for q in &holes {
        let col = ColliderBuilder::cuboid(
            real(hs * M_PER_MM),
            real(hs * M_PER_MM),
            real(g.peg_length_mm / 2.0 * M_PER_MM),
        )
        .translation(v3_mm([
            q[0],
            q[1],
            -(g.tool_length_mm + g.peg_length_mm / 2.0),
        ]))
        .density(real(g.peg_density_kg_m3))
        .active_hooks(ActiveHooks::MODIFY_SOLVER_CONTACTS)
        .friction(real(p.friction))
        .friction_combine_rule(CoefficientCombineRule::Min)
        .collision_groups(groups);
        world.insert_collider(col, Some(pegs));
    }
    if g.holder_mass_kg > 0.0 {
        world.bodies[pegs].set_additional_mass_properties(
            MassProperties::new(
                Vector::ZERO,
                real(g.holder_mass_kg),
                Vector::splat(real(holder_inertia(g))),
            ),
            true,
        );
    }
    world.bodies[pegs].recompute_mass_properties_from_colliders(&world.colliders);
    let mass_kg = from_real(world.bodies[pegs].mass());
    let local_com_m = to_f64(world.bodies[pegs].local_center_of_mass());

    let ee = world.insert_body(RigidBodyBuilder::kinematic_position_based().pose(start));

    let mut inertia = inertia_about_centre(g, &holes, mass_each);
    let centre_m = g.compliance_centre_mm * M_PER_MM;
    for (k, v) in inertia.iter_mut().enumerate() {
        // The holder mass sits at the sensor point: its parallel-axis term about a lower centre
        // (none for the default centre, where this adds exactly 0).
        let lever = if k < 2 { centre_m * centre_m } else { 0.0 };
        *v += holder_inertia(g) + g.holder_mass_kg * lever;
    }
    // The spring acts at the compliance centre on both bodies (identity at the sensor point).
    let anchor = if centre_m == 0.0 {
        Pose::IDENTITY
    } else {
        Pose::from_translation(vector(0.0, 0.0, -centre_m))
    };
    let mut joint = GenericJointBuilder::new(JointAxesMask::empty())
        .local_frame1(anchor)
        .local_frame2(anchor)
        .contacts_enabled(false);
    let axes = [
        JointAxis::LinX,
        JointAxis::LinY,
        JointAxis::LinZ,
        JointAxis::AngX,
        JointAxis::AngY,
        JointAxis::AngZ,
    ];
    for (i, axis) in axes.into_iter().enumerate() {
        let k = p.coupling_stiffness[i];
        let moved = if i < 3 { mass_kg } else { inertia[i - 3] };
        let c = 2.0 * p.coupling_damping_ratios[i] * (k * moved).sqrt();
        // Force-based: stiffness in N/m and N·m/rad, independent of the held mass.
        joint = joint
            .motor_model(axis, MotorModel::ForceBased)
            .motor_position(axis, 0.0, real(k), real(c));
    }
    let mut joint = joint.build();
    if crate::wrist::OUTSIDE_SOLVER {
        // The motors keep their data for `wrist::WristSpring`; with no motor axis Rapier builds
        // no row for them.
        joint.motor_axes = JointAxesMask::empty();
    }
    let joint = world.insert_impulse_joint(ee, pegs, joint);

    SceneInfo {
        ee,
        pegs,
        block,
        joint,
        mass_kg,
        local_com_m,
        compliance_centre_m: centre_m,
        hole_centres_mm: holes,
        block_colliders: cuboids.len() + wedges.len(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Whether a point (mm) lies strictly inside one of the (centre, half-extent) boxes.
    fn inside_any(boxes: &[([f64; 3], [f64; 3])], p: [f64; 3]) -> bool {
        boxes
            .iter()
            .any(|(c, h)| (0..3).all(|k| (p[k] - c[k]).abs() < h[k]))
    }

    #[test]
    fn block_has_three_holes_and_a_floor() {
        let g = GeometryConfig::default();
        let holes = vec![[-25.0, -20.0], [25.0, -20.0], [-25.0, 20.0]];
        let boxes = block_cuboids_mm(&g, &holes);
        // Points at hole centres are free; a point between holes is solid.
        let solid = |x: f64, y: f64, z: f64| inside_any(&boxes, [x, y, z]);
        for h in &holes {
            assert!(!solid(h[0], h[1], -15.0));
            assert!(!solid(h[0] + 4.9, h[1] - 4.9, -29.9));
            assert!(solid(h[0], h[1], -30.5), "floor under hole");
            assert!(solid(h[0] + 5.1, h[1], -15.0), "wall beside hole");
        }
        assert!(
            solid(25.0, 20.0, -15.0),
            "the missing fourth corner is solid"
        );
        assert!(solid(0.0, 0.0, -1.0));
        // Volume of the block equals the bounding box minus the three holes.
        let vol: f64 = boxes.iter().map(|(_, h)| 8.0 * h[0] * h[1] * h[2]).sum();
        let expected = 90.0 * 80.0 * 40.0 - 3.0 * 10.0 * 10.0 * 30.0;
        assert!((vol - expected).abs() < 1e-6, "{vol} vs {expected}");
    }

    #[test]
    fn a_chamfer_leaves_a_ring_that_four_convex_walls_per_hole_fill() {
        let g = GeometryConfig {
            chamfer_mm: 0.5,
            ..GeometryConfig::default()
        };
        let holes = vec![[-25.0, -20.0], [25.0, -20.0], [-25.0, 20.0]];
        let boxes = block_cuboids_mm(&g, &holes);
        let solid = |x: f64, y: f64, z: f64| inside_any(&boxes, [x, y, z]);
        for h in &holes {
            assert!(
                !solid(h[0] + 5.25, h[1], -15.0),
                "the ring is left to the convex walls"
            );
            assert!(solid(h[0] + 5.6, h[1], -0.25), "cuboids beyond the ring");
        }
        let walls = chamfer_walls_mm(&g, &holes);
        assert_eq!(walls.len(), 12);
        // Every wall vertex lies in its hole's ring, between the floor and the top face.
        for (w, h) in walls.iter().zip(holes.iter().flat_map(|h| [h; 4])) {
            for p in w {
                let r = (p[0] - h[0]).abs().max((p[1] - h[1]).abs());
                assert!(
                    (5.0 - 1e-9..=5.5 + 1e-9).contains(&r) && (-30.0..=0.0).contains(&p[2]),
                    "{p:?}"
                );
            }
        }
    }

    #[test]
    fn scene_mass_matches_three_steel_pegs() {
        let (world, info) = build(&SimConfig::paper());
        let expected = 3.0 * 9.9 * 9.9 * 30.0 * 1e-9 * 7850.0;
        assert!((info.mass_kg - expected).abs() < 1e-9 * expected.max(1.0));
        assert!(world.bodies[info.pegs].is_dynamic());
        assert!(world.bodies[info.ee].is_kinematic());
    }
}
