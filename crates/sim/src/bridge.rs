//! The bridge from a [`Model`] to a rapier multibody.
//!
//! * One rapier rigid body per moving joint's child (a link with every link fixed to
//!   it), with exactly the model's mass, centre of mass and inertia tensor (no
//!   colliders, so no mass from shapes and no contacts), placed in the model's internal
//!   body frame (a one-axis joint's axis along local `z`).
//! * One multibody joint per moving joint, in rapier's reduced coordinates
//!   (`MultibodyJointSet`): frame 1 is the model's fixed placement of the joint in the
//!   parent body. One-axis joints: both frames rotated so that rapier's free `x` axis is
//!   the body `z` axis. Free-flyer, planar and spherical joints: a generic joint with
//!   Pinocchio's free axes, their coordinates converted to the model's (see
//!   [`Testbed`]). Rapier's default angular joint damping (0.1) is switched off; with
//!   [`TestbedOptions::joint_dynamics`] the model's joint damping and dry friction
//!   ([`Model::damping`], [`Model::friction`]) take its place.
//! * Joint torques are applied as a wrench on the child and the opposite wrench on the
//!   parent, at the child frame's origin: the generalized force of such a pair is
//!   exactly the joint's.
//! * One solver iteration per step: the step is then semi-implicit Euler on rapier's
//!   own forward dynamics.
//! * With [`TestbedOptions::contacts`] (see [`crate::contacts`]): the URDF's collision
//!   shapes as colliders of density 0 on the bodies (the mass properties stay the
//!   model's), a static ground, and more solver iterations (substeps) and
//!   stabilization iterations per step; without it the world has no collider and the
//!   step is exactly the one above.

use nalgebra::{Isometry3, Matrix3, Vector3};
use opspace::{forward_kinematics, Data, JointKind, Model};

use crate::contacts::{ContactOptions, ContactReading, Geometry};
use crate::error::{SimError, DIVERGED};
use rapier3d_f64::glamx::{DMat3, DQuat, DVec3};
use rapier3d_f64::prelude::*;

/// Whether rapier enforces the model's position limits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum JointLimits {
    /// Free joints: what the agreement tests compare with ABA.
    #[default]
    Free,
    /// The model's finite position limits enforced by rapier's joint limits.
    Enforced,
}

/// How a [`Testbed`] is set up.
#[derive(Debug, Clone, PartialEq)]
pub struct TestbedOptions {
    /// The time step (s), finite and positive; default 1 ms.
    pub dt: f64,
    /// Joint limits (default [`JointLimits::Free`]).
    pub limits: JointLimits,
    /// Contacts with a ground (default `None`: no collider at all).
    pub contacts: Option<ContactOptions>,
    /// Apply the model's passive joint dynamics (default `false`: the rigid-body
    /// dynamics of `A`, `b`, `g`, what the agreement tests compare with ABA): each
    /// velocity coordinate's viscous damping `−d q̇` ([`Model::damping`]) as rapier's
    /// multibody damping, implicit in the step (stable for any `d`), and its dry friction
    /// ([`Model::friction`]) as rapier's multibody dry friction (MuJoCo's
    /// `frictionloss`): a velocity constraint whose impulse is bounded by `friction · dt`,
    /// which holds the joint still under a smaller torque and opposes its motion with the
    /// whole friction otherwise. On a multi-axis joint both act on each of rapier's axes
    /// (the parent frame's).
    pub joint_dynamics: bool,
}

impl Default for TestbedOptions {
    fn default() -> Self {
        Self {
            dt: 1e-3,
            limits: JointLimits::Free,
            contacts: None,
            joint_dynamics: false,
        }
    }
}

impl TestbedOptions {
    /// Free joints with time step `dt`.
    pub fn free(dt: f64) -> Self {
        Self {
            dt,
            limits: JointLimits::Free,
            ..Self::default()
        }
    }

    /// Enforced joint limits with time step `dt`.
    pub fn with_limits(dt: f64) -> Self {
        Self {
            dt,
            limits: JointLimits::Enforced,
            ..Self::default()
        }
    }

    /// The same options with the model's joint damping and friction applied
    /// ([`TestbedOptions::joint_dynamics`]).
    pub fn with_joint_dynamics(mut self) -> Self {
        self.joint_dynamics = true;
        self
    }

    /// The same options with contacts.
    pub fn with_contacts(mut self, contacts: ContactOptions) -> Self {
        self.contacts = Some(contacts);
        self
    }
}

/// `dt` as a time step: finite and positive.
pub(crate) fn check_time_step(dt: f64) -> Result<(), SimError> {
    if dt.is_finite() && dt > 0.0 && dt <= 1.0 {
        Ok(())
    } else {
        Err(SimError::Option {
            name: "dt",
            reason: format!("the time step must be in (0, 1] s, got {dt}"),
        })
    }
}

fn v3(v: &Vector3<f64>) -> DVec3 {
    DVec3::new(v.x, v.y, v.z)
}

fn m3(m: &Matrix3<f64>) -> DMat3 {
    DMat3::from_cols(
        DVec3::new(m[(0, 0)], m[(1, 0)], m[(2, 0)]),
        DVec3::new(m[(0, 1)], m[(1, 1)], m[(2, 1)]),
        DVec3::new(m[(0, 2)], m[(1, 2)], m[(2, 2)]),
    )
}

fn quat(m: &Matrix3<f64>) -> DQuat {
    DQuat::from_mat3(&m3(m)).normalize()
}

fn pose(i: &Isometry3<f64>) -> Pose {
    let q = i.rotation.quaternion();
    Pose::from_parts(
        v3(&i.translation.vector),
        DQuat::from_xyzw(q.i, q.j, q.k, q.w).normalize(),
    )
}

fn nv3(v: DVec3) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// Rapier mass properties from a centre of mass and an inertia tensor about it (body
/// frame). The tensor is diagonalized here with nalgebra's symmetric eigensolver and the
/// principal frame made a proper rotation: parry's own `with_inertia_matrix` loses
/// accuracy on tensors with repeated principal moments (a box with two equal sides),
/// which showed as percent-level errors in the accelerations of such links.
fn mass_properties(com: &Vector3<f64>, mass: f64, inertia: &Matrix3<f64>) -> MassProperties {
    let eig = nalgebra::SymmetricEigen::new(*inertia);
    let mut vecs = eig.eigenvectors;
    // Orthonormalize (Gram–Schmidt) and make the frame right-handed.
    let c0 = vecs.column(0).normalize();
    let mut c1 = vecs.column(1) - c0 * c0.dot(&vecs.column(1));
    c1 = c1.normalize();
    let c2 = c0.cross(&c1);
    vecs = Matrix3::from_columns(&[c0, c1, c2]);
    let principal = Vector3::new(
        (vecs.column(0).transpose() * inertia * vecs.column(0))[0].max(0.0),
        (vecs.column(1).transpose() * inertia * vecs.column(1))[0].max(0.0),
        (vecs.column(2).transpose() * inertia * vecs.column(2))[0].max(0.0),
    );
    MassProperties::with_principal_inertia_frame(v3(com), mass, v3(&principal), quat(&vecs))
}

/// The most degrees of freedom a [`Testbed`] simulates: 512 (rapier's multibody step
/// grows as n³, about a second a step at 500).
pub const MAX_DOF: usize = 512;

/// How one rapier multibody joint moves its child.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum UnitKind {
    /// About the body `z` (rapier's `AngX` in frames rotated `x → z`).
    Revolute,
    /// Along the body `z` (rapier's `LinX` likewise).
    Prismatic,
    /// A free-flyer: all six axes of a generic joint free, frames not rotated.
    Floating,
    /// A planar joint: `LinX`, `LinY` and `AngZ` free in the body frame (whose `z` is the
    /// plane normal).
    Planar,
    /// A spherical joint: the three angular axes of a generic joint free, frames not
    /// rotated.
    Spherical,
}

/// One moving joint of the model as one rapier multibody joint. A free-flyer, planar or
/// spherical joint is several model axes (velocity indices `v0..v0 + nv`) and one rapier joint.
#[derive(Debug, Clone)]
struct Unit {
    kind: UnitKind,
    /// The model joint's kind (its `nq` and `nv`).
    joint: JointKind,
    /// The model's first velocity index and first configuration index of the joint.
    v0: usize,
    q0: usize,
    /// The rapier body it moves (the model's last axis body of the joint).
    body: RigidBodyHandle,
    /// The unit moving the parent body (`None`: the fixed base).
    parent: Option<usize>,
    /// Multibody link id and rapier's generalized index of the joint's first velocity.
    link: usize,
    dof: usize,
    /// Centre of mass of the body in its frame.
    com: DVec3,
}

/// The rapier world of one model.
///
/// Free-flyer, planar and spherical joints are rapier generic multibody joints with the
/// free axes of Pinocchio's conventions; rapier's coordinates are the child frame's
/// translation and rotation in the parent joint frame with velocities in the *parent*
/// joint frame's axes, converted here to the model's `q` (`[x y z qx qy qz qw]`,
/// `[x y cos sin]`, `[qx qy qz qw]`) and child-frame velocities `v = [Rᵀṗ; Rᵀω]` (`Rᵀω`
/// for a spherical joint) on every read and write.
pub struct Testbed {
    world: PhysicsWorld,
    /// The model this testbed was built from (for `check_q` and the errors).
    model: Model,
    n: usize,
    nq: usize,
    base: RigidBodyHandle,
    units: Vec<Unit>,
    /// A displacement of the generalized coordinates (`set_state`).
    disp: Vec<f64>,
    handle0: MultibodyJointHandle,
    time: f64,
    /// The joint torques of the current step, external forces included.
    tau: Vec<f64>,
    /// The joint positions (nq) and velocities (nv) read back after the last step.
    q: Vec<f64>,
    qd: Vec<f64>,
    /// The workspace of the model this testbed was built from (for `Jᵀ f`).
    data: Data,
    /// One reading per colliding link (collider `user_data` = index + 1); empty without
    /// contacts.
    readings: Vec<ContactReading>,
    /// The contact points of the last step (`read_contacts`' buffer).
    contact_points: Vec<(usize, DVec3, f64, DVec3, DVec3)>,
}

impl Testbed {
    /// Builds the rapier multibody of `model` at its neutral configuration (at most
    /// [`MAX_DOF`] degrees of freedom).
    pub fn new(model: &Model, options: TestbedOptions) -> Result<Self, SimError> {
        let TestbedOptions {
            dt,
            limits,
            contacts,
            joint_dynamics,
        } = options;
        check_time_step(dt)?;
        if let Some(c) = &contacts {
            c.check()?;
        }
        let with_limits = limits == JointLimits::Enforced;
        let n = model.dof();
        if n == 0 {
            return Err(SimError::Build("the model has no moving joint".into()));
        }
        if n > MAX_DOF {
            return Err(SimError::Build(format!(
                "the model has {n} degrees of freedom, more than the {MAX_DOF} the testbed simulates (rapier's multibody step grows as n³: a second a step at 500)"
            )));
        }
        let mut world = PhysicsWorld::default();
        let g = model.gravity_vector();
        world.gravity = v3(&g);
        world.integration_parameters.dt = dt;
        world.integration_parameters.num_solver_iterations = 1;
        let base = world.bodies.insert(RigidBodyBuilder::fixed().build());
        let mut data = Data::new(model);
        forward_kinematics(model, &mut data, &model.neutral())?;
        // Rapier's free axis is x; the model's one-axis joints move along the body z.
        let q_xz = DQuat::from_rotation_y(-std::f64::consts::FRAC_PI_2);
        let armature: Vec<f64> = model.armature().collect();
        // The unit moving each model body (the axes of a multi-axis joint share one).
        let mut unit_of = vec![0usize; n];
        let mut units: Vec<Unit> = Vec::new();
        let mut joints = Vec::new();
        let mut k = 0;
        while k < n {
            let j = model.velocity_joint(k);
            let kind = match j.kind {
                JointKind::Floating => UnitKind::Floating,
                JointKind::Planar => UnitKind::Planar,
                JointKind::Spherical => UnitKind::Spherical,
                JointKind::Prismatic => UnitKind::Prismatic,
                _ => UnitKind::Revolute,
            };
            let nv = j.kind.nv();
            let last = k + nv - 1;
            if nv > 1 {
                // Rapier's armature acts on its own velocity axes (the parent frame's):
                // the same as the model's child-frame one only when equal on the axes
                // that rotate into each other.
                let groups: &[&[usize]] = match kind {
                    UnitKind::Floating => &[&[0, 1, 2], &[3, 4, 5]],
                    UnitKind::Spherical => &[&[0, 1, 2]],
                    _ => &[&[0, 1]],
                };
                for grp in groups {
                    let a0 = armature[k + grp[0]];
                    if grp.iter().any(|&i| armature[k + i] != a0) {
                        return Err(SimError::Build(format!(
                            "joint '{}' has different armatures on axes that rotate into each other; the testbed needs them equal",
                            model.velocity_joint(k + grp[0]).name
                        )));
                    }
                }
            }
            let li = model.body_inertia(last);
            let mprops = mass_properties(&li.com, li.mass, &li.inertia);
            let pose =
                Pose::from_parts(v3(data.body_position(last)), quat(data.body_rotation(last)));
            let rb = RigidBodyBuilder::dynamic()
                .pose(pose)
                .additional_mass_properties(mprops)
                .can_sleep(false)
                .build();
            let h = world.bodies.insert(rb);
            let parent = model.parent(k).map(|p| unit_of[p]);
            let (tree_rot, tree_pos) = model.body_tree_placement(k);
            let (mask, frame1, frame2) = match kind {
                UnitKind::Revolute | UnitKind::Prismatic => (
                    if kind == UnitKind::Prismatic {
                        JointAxesMask::LOCKED_PRISMATIC_AXES
                    } else {
                        JointAxesMask::LOCKED_REVOLUTE_AXES
                    },
                    Pose::from_parts(v3(&tree_pos), quat(&tree_rot) * q_xz),
                    Pose::from_parts(DVec3::ZERO, q_xz),
                ),
                UnitKind::Floating => (
                    JointAxesMask::empty(),
                    Pose::from_parts(v3(&tree_pos), quat(&tree_rot)),
                    Pose::IDENTITY,
                ),
                UnitKind::Planar => (
                    JointAxesMask::LIN_Z | JointAxesMask::ANG_X | JointAxesMask::ANG_Y,
                    Pose::from_parts(v3(&tree_pos), quat(&tree_rot)),
                    Pose::IDENTITY,
                ),
                UnitKind::Spherical => (
                    JointAxesMask::LOCKED_SPHERICAL_AXES,
                    Pose::from_parts(v3(&tree_pos), quat(&tree_rot)),
                    Pose::IDENTITY,
                ),
            };
            let mut builder = GenericJointBuilder::new(mask)
                .local_frame1(frame1)
                .local_frame2(frame2);
            if contacts.is_some() {
                // A joint's two bodies never collide (their shapes touch at the joint).
                builder = builder.contacts_enabled(false);
            }
            let lim = j.limits;
            if with_limits && nv == 1 && lim.is_bounded() {
                let axis = if kind == UnitKind::Prismatic {
                    JointAxis::LinX
                } else {
                    JointAxis::AngX
                };
                builder = builder.limits(axis, [lim.lower, lim.upper]);
            }
            let parent_handle = parent.map(|p| units[p].body).unwrap_or(base);
            let jh = world
                .multibody_joints
                .insert(parent_handle, h, builder.build(), true)
                .ok_or_else(|| SimError::Build(format!("joint '{}' was refused", j.name)))?;
            for u in unit_of.iter_mut().take(last + 1).skip(k) {
                *u = units.len();
            }
            units.push(Unit {
                kind,
                joint: j.kind,
                v0: k,
                q0: model.q_index(k),
                body: h,
                parent,
                link: 0,
                dof: 0,
                com: v3(&li.com),
            });
            joints.push(jh);
            k += nv;
        }
        {
            let (mb, _) = world
                .multibody_joints
                .get_mut(joints[0])
                .ok_or_else(|| SimError::Build("no multibody".into()))?;
            // Settles the root type (the fixed base: no root degrees of freedom).
            mb.forward_kinematics(&world.bodies, true);
            mb.damping_mut().fill(0.0);
            if mb.ndofs() != n {
                return Err(SimError::Build(format!(
                    "the multibody has {} degrees of freedom, the model {n}",
                    mb.ndofs()
                )));
            }
        }
        for (u, jh) in units.iter_mut().zip(&joints) {
            u.link = world
                .multibody_joints
                .get(*jh)
                .map(|(_, id)| id)
                .ok_or_else(|| SimError::Build("lost a link".into()))?;
        }
        {
            let mb = world
                .multibody_joints
                .get_mut(joints[0])
                .ok_or_else(|| SimError::Build("lost the multibody".into()))?
                .0;
            for u in units.iter_mut() {
                u.dof = Self::dof_index(mb, u.link);
                // The model's armature is rapier's (MuJoCo's) multibody armature:
                // inertia added to the joint's diagonal of the mass matrix, as in `A`.
                for i in 0..u.joint.nv() {
                    mb.armature_mut()[u.dof + i] = armature[u.v0 + i];
                }
                if joint_dynamics {
                    let d = model.velocity_joint(u.v0).dynamics;
                    for i in 0..u.joint.nv() {
                        mb.damping_mut()[u.dof + i] = d.damping;
                        mb.frictions_mut()[u.dof + i] = d.friction;
                    }
                }
            }
        }
        let readings = match &contacts {
            Some(c) => Self::add_contacts(&mut world, model, c, base, &units)?,
            None => Vec::new(),
        };
        let nq = model.nq();
        let mut tb = Self {
            disp: vec![0.0; n],
            world,
            model: model.clone(),
            n,
            nq,
            base,
            units,
            handle0: joints[0],
            time: 0.0,
            tau: vec![0.0; n],
            q: vec![0.0; nq],
            qd: vec![0.0; n],
            data,
            readings,
            contact_points: Vec::new(),
        };
        tb.read_back();
        Ok(tb)
    }

    /// Number of velocity coordinates (`nv`, the length of `qd` and of the torques).
    pub fn dof(&self) -> usize {
        self.n
    }

    /// Number of configuration coordinates (`nq`, the length of `q`).
    pub fn nq(&self) -> usize {
        self.nq
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Sets the simulated time (a restored testbed continues its clock; finite, ≥ 0).
    pub fn set_time(&mut self, time: f64) -> Result<(), SimError> {
        if !(time.is_finite() && time >= 0.0) {
            return Err(SimError::Option {
                name: "time",
                reason: format!("must be finite and non-negative, got {time}"),
            });
        }
        self.time = time;
        Ok(())
    }

    /// The time step.
    pub fn dt(&self) -> f64 {
        self.world.integration_parameters.dt
    }

    /// The contact force on each colliding link as of the last step, in the order of
    /// the links' first shapes (every colliding link, with zeros when it touches
    /// nothing); empty without contacts.
    pub fn contact_forces(&self) -> &[ContactReading] {
        &self.readings
    }

    /// World pose of frame (link) `name` at the current state.
    pub fn frame_pose(&mut self, name: &str) -> Result<Isometry3<f64>, SimError> {
        let id = self.model.frame_id(name)?;
        forward_kinematics(&self.model, &mut self.data, &self.q)?;
        Ok(opspace::frame_pose(&self.model, &self.data, id)?)
    }

    /// The colliders of `c` and the ground; the solver settings for contacts.
    fn add_contacts(
        world: &mut PhysicsWorld,
        model: &Model,
        c: &ContactOptions,
        base: RigidBodyHandle,
        units: &[Unit],
    ) -> Result<Vec<ContactReading>, SimError> {
        let p = &mut world.integration_parameters;
        p.num_solver_iterations = c.solver_iterations;
        p.num_internal_stabilization_iterations = c.stabilization_iterations;
        // The readout reads the manifolds the solver saw: no clustering, and every pair
        // recomputed every step.
        p.contact_clustering = false;
        p.contact_recycling = false;
        p.friction_model = FrictionModel::Coulomb;
        // The rapier body of each model body that carries one (a multi-axis joint's
        // last axis body).
        let mut handle_of: Vec<Option<RigidBodyHandle>> = vec![None; model.dof()];
        for u in units {
            handle_of[u.v0 + u.joint.nv() - 1] = Some(u.body);
        }
        if let Some(links) = &c.links {
            for l in links {
                model.frame_id(l).map_err(|_| SimError::Option {
                    name: "links",
                    reason: format!("'{l}' is not a link (frame) of the model"),
                })?;
                if !c.shapes.iter().any(|s| &s.link == l) {
                    return Err(SimError::Option {
                        name: "links",
                        reason: format!("link '{l}' has no collision shape"),
                    });
                }
            }
        }
        let robot = InteractionGroups::new(
            Group::GROUP_1,
            if c.self_collisions {
                Group::GROUP_1 | Group::GROUP_2
            } else {
                Group::GROUP_2
            },
            InteractionTestMode::And,
        );
        let mut readings: Vec<ContactReading> = Vec::new();
        for s in &c.shapes {
            if c.links.as_ref().is_some_and(|l| !l.contains(&s.link)) {
                continue;
            }
            let id = model.frame_id(&s.link).map_err(|_| SimError::Option {
                name: "shapes",
                reason: format!("link '{}' is not a link (frame) of the model", s.link),
            })?;
            let parent = match model.frames()[id].body {
                None => base,
                Some(b) => handle_of[b].ok_or_else(|| {
                    SimError::Build(format!(
                        "link '{}' is on an inner axis of a multi-axis joint",
                        s.link
                    ))
                })?,
            };
            let index = match readings.iter().position(|r| r.link == s.link) {
                Some(i) => i,
                None => {
                    readings.push(ContactReading::new(&s.link, id));
                    readings.len() - 1
                }
            };
            let (builder, turn) = match s.geometry {
                Geometry::Box { size } => (
                    ColliderBuilder::cuboid(size.x / 2.0, size.y / 2.0, size.z / 2.0),
                    false,
                ),
                Geometry::Sphere { radius } => (ColliderBuilder::ball(radius), false),
                // Rapier's cylinder is along its y axis, URDF's along z.
                Geometry::Cylinder { radius, length } => {
                    (ColliderBuilder::cylinder(length / 2.0, radius), true)
                }
                Geometry::Capsule { radius, length } => {
                    (ColliderBuilder::capsule_z(length / 2.0, radius), false)
                }
            };
            let mut at = model.frame_placement(id) * s.origin;
            if turn {
                at *= nalgebra::UnitQuaternion::from_axis_angle(
                    &Vector3::x_axis(),
                    std::f64::consts::FRAC_PI_2,
                );
            }
            let collider = builder
                .position(pose(&at))
                .density(0.0)
                .friction(c.friction)
                .restitution(c.restitution)
                .collision_groups(robot)
                .user_data(index as u128 + 1)
                .build();
            world
                .colliders
                .insert_with_parent(collider, parent, &mut world.bodies);
        }
        // The ground: a 200 m × 200 m slab, 2 m thick, its top face at the height.
        let ground = ColliderBuilder::cuboid(100.0, 100.0, 1.0)
            .position(Pose::from_parts(
                DVec3::new(0.0, 0.0, c.ground_height - 1.0),
                DQuat::IDENTITY,
            ))
            .friction(c.friction)
            .restitution(c.restitution)
            .collision_groups(InteractionGroups::new(
                Group::GROUP_2,
                Group::GROUP_1,
                InteractionTestMode::And,
            ))
            .build();
        world.colliders.insert(ground);
        Ok(readings)
    }

    /// Sums the contact impulses of the last step per link (see [`ContactReading`]).
    fn read_contacts(&mut self) {
        if self.readings.is_empty() {
            return;
        }
        let inv_dt = 1.0 / self.dt();
        for r in self.readings.iter_mut() {
            r.force = Vector3::zeros();
            r.normal_force = 0.0;
            r.tangential_force = Vector3::zeros();
            r.center_of_pressure = Vector3::zeros();
            r.torque = Vector3::zeros();
            r.points = 0;
        }
        // (link index, world point, normal force, total force) of each point, and the
        // normal-force-weighted sum of the points per link.
        let points = &mut self.contact_points;
        points.clear();
        for pair in self.world.narrow_phase.contact_pairs() {
            let (Some(c1), Some(c2)) = (
                self.world.colliders.get(pair.collider1),
                self.world.colliders.get(pair.collider2),
            ) else {
                continue;
            };
            let (l1, l2) = (c1.user_data as usize, c2.user_data as usize);
            if l1 == 0 && l2 == 0 {
                continue;
            }
            for m in pair.solver_manifolds() {
                // The force on collider 1 is along −normal (rapier's `dir1`); its
                // friction is in the solver's basis (t1, dir1 × t1), recovered from the
                // last substep's friction impulse, which rapier keeps in world axes too.
                let dir1 = -m.data.normal;
                for pt in &m.points {
                    let d = &pt.data;
                    if d.impulse == 0.0 && d.tangent_impulse.norm_squared() == 0.0 {
                        continue;
                    }
                    let w = d.warmstart_tangent_world;
                    let (wx, wy) = (d.warmstart_tangent_impulse.x, d.warmstart_tangent_impulse.y);
                    let r2 = wx * wx + wy * wy;
                    let tangent = if r2 > 0.0 && w.length_squared() > 0.0 {
                        // w = wx t1 + wy t2 with t2 = dir1 × t1.
                        let t1 = ((w * wx - dir1.cross(w) * wy) / r2).normalize_or_zero();
                        let t2 = dir1.cross(t1);
                        t1 * d.tangent_impulse.x + t2 * d.tangent_impulse.y
                    } else {
                        DVec3::ZERO
                    };
                    let fn1 = d.impulse * inv_dt;
                    let ft1 = tangent * inv_dt;
                    let p = (*c1.position() * pt.local_p1 + *c2.position() * pt.local_p2) * 0.5;
                    if l1 > 0 {
                        points.push((l1 - 1, p, fn1, dir1 * fn1 + ft1, ft1));
                    }
                    if l2 > 0 {
                        points.push((l2 - 1, p, fn1, -(dir1 * fn1 + ft1), -ft1));
                    }
                }
            }
        }
        for &(i, p, fnorm, f, ft) in points.iter() {
            let r = &mut self.readings[i];
            r.force += nv3(f);
            r.normal_force += fnorm;
            r.tangential_force += nv3(ft);
            r.points += 1;
            // The weighted sum, divided below.
            r.center_of_pressure += nv3(p) * fnorm;
        }
        for r in self.readings.iter_mut() {
            if r.normal_force > 0.0 {
                r.center_of_pressure /= r.normal_force;
            }
        }
        for &(i, p, _, f, _) in points.iter() {
            let r = &mut self.readings[i];
            r.torque += (nv3(p) - r.center_of_pressure).cross(&nv3(f));
        }
    }

    /// `Ok` when `x` has `n` finite entries within ±`bound`: a state's within
    /// ±[`MAX_INPUT`](opspace::MAX_INPUT); torques only finite (`f64::MAX`), so that a run
    /// whose torques blow up ends as diverged, with its time.
    fn check(argument: &'static str, x: &[f64], n: usize, bound: f64) -> Result<(), SimError> {
        if x.len() != n {
            return Err(SimError::Dimension {
                argument,
                expected: n,
                actual: x.len(),
            });
        }
        if let Some(index) = x.iter().position(|v| !(v.is_finite() && v.abs() <= bound)) {
            return Err(SimError::Model(opspace::Error::NonFinite {
                argument,
                index,
            }));
        }
        Ok(())
    }

    /// Rapier's generalized index of the joint moving multibody link `link`.
    fn dof_index(mb: &Multibody, link: usize) -> usize {
        mb.link(link)
            .map(|l| l.assembly_id())
            .expect("a link of the multibody")
    }

    /// Reads the joint positions and velocities back from the multibody, in the model's
    /// coordinates (velocities: the multibody's generalized velocity, rotated into the
    /// child frame for multi-axis joints; rigid-body velocities after a step are not
    /// used).
    fn read_back(&mut self) {
        let mb = self
            .world
            .multibody_joints
            .get(self.handle0)
            .expect("the testbed's multibody")
            .0;
        let gv = mb.generalized_velocity();
        for u in &self.units {
            let joint = mb.link(u.link).expect("a link of the multibody").joint();
            let c = joint.coords();
            let (q, v, d) = (u.q0, u.v0, u.dof);
            match u.kind {
                UnitKind::Revolute if u.joint == JointKind::Continuous => {
                    let (sn, co) = c[3].sin_cos();
                    self.q[q] = co;
                    self.q[q + 1] = sn;
                    self.qd[v] = gv[d];
                }
                UnitKind::Revolute => {
                    self.q[q] = c[3];
                    self.qd[v] = gv[d];
                }
                UnitKind::Prismatic => {
                    self.q[q] = c[0];
                    self.qd[v] = gv[d];
                }
                UnitKind::Floating => {
                    let r = joint.joint_rot().normalize();
                    self.q[q..q + 3].copy_from_slice(&[c[0], c[1], c[2]]);
                    self.q[q + 3..q + 7].copy_from_slice(&[r.x, r.y, r.z, r.w]);
                    let lin = r.inverse() * DVec3::new(gv[d], gv[d + 1], gv[d + 2]);
                    let ang = r.inverse() * DVec3::new(gv[d + 3], gv[d + 4], gv[d + 5]);
                    self.qd[v..v + 6].copy_from_slice(&[lin.x, lin.y, lin.z, ang.x, ang.y, ang.z]);
                }
                UnitKind::Spherical => {
                    let r = joint.joint_rot().normalize();
                    self.q[q..q + 4].copy_from_slice(&[r.x, r.y, r.z, r.w]);
                    let ang = r.inverse() * DVec3::new(gv[d], gv[d + 1], gv[d + 2]);
                    self.qd[v..v + 3].copy_from_slice(&[ang.x, ang.y, ang.z]);
                }
                UnitKind::Planar => {
                    let (s, co) = c[5].sin_cos();
                    self.q[q..q + 4].copy_from_slice(&[c[0], c[1], co, s]);
                    // Rz(θ)ᵀ [ẋ, ẏ].
                    let (xd, yd) = (gv[d], gv[d + 1]);
                    self.qd[v..v + 3].copy_from_slice(&[
                        co * xd + s * yd,
                        -s * xd + co * yd,
                        gv[d + 2],
                    ]);
                }
            }
        }
    }

    /// Joint positions (`nq`), as of the last step.
    pub fn q(&self) -> &[f64] {
        &self.q
    }

    /// Joint velocities `v` (`nv`; child-frame twists for free-flyer and planar joints,
    /// child-frame angular velocities for spherical ones), as of the last step: Python's
    /// `Testbed.v`.
    pub fn v(&self) -> &[f64] {
        &self.qd
    }

    /// Joint velocities: the same as [`Testbed::v`] (the older spelling, kept for one
    /// release).
    #[deprecated(note = "use `Testbed::v`: velocities are `v` throughout")]
    pub fn qd(&self) -> &[f64] {
        &self.qd
    }

    /// Sets the joint positions (`nq`, checked as [`Model::check_q`] does) and
    /// velocities (`nv`).
    pub fn set_state(&mut self, q: &[f64], qd: &[f64]) -> Result<(), SimError> {
        Self::check("q", q, self.nq, opspace::MAX_INPUT)?;
        Self::check("qd", qd, self.n, opspace::MAX_INPUT)?;
        self.model.check_q(q)?;
        let (mb, _) = self
            .world
            .multibody_joints
            .get_mut(self.handle0)
            .expect("the testbed's multibody");
        // Buffers sized at construction (the multibody has exactly n degrees of
        // freedom): no allocation.
        for u in &self.units {
            let joint = mb.link(u.link).expect("a link of the multibody").joint();
            let c = joint.coords();
            let (i, d) = (u.q0, u.dof);
            match u.kind {
                UnitKind::Revolute if u.joint == JointKind::Continuous => {
                    // The angle of (cos θ, sin θ), without letting rapier's coordinate
                    // wind up.
                    let dt = q[i + 1].atan2(q[i]) - c[3];
                    self.disp[d] = dt.sin().atan2(dt.cos());
                }
                UnitKind::Revolute => self.disp[d] = q[i] - c[3],
                UnitKind::Prismatic => self.disp[d] = q[i] - c[0],
                UnitKind::Floating => {
                    for a in 0..3 {
                        self.disp[d + a] = q[i + a] - c[a];
                    }
                    // Rapier turns the joint by `exp(disp) · R`: disp = log(R_new Rᵀ).
                    let r_new =
                        DQuat::from_xyzw(q[i + 3], q[i + 4], q[i + 5], q[i + 6]).normalize();
                    let rot = (r_new * joint.joint_rot().inverse()).to_scaled_axis();
                    self.disp[d + 3..d + 6].copy_from_slice(&[rot.x, rot.y, rot.z]);
                }
                UnitKind::Spherical => {
                    // As the free-flyer's rotation: disp = log(R_new Rᵀ).
                    let r_new = DQuat::from_xyzw(q[i], q[i + 1], q[i + 2], q[i + 3]).normalize();
                    let rot = (r_new * joint.joint_rot().inverse()).to_scaled_axis();
                    self.disp[d..d + 3].copy_from_slice(&[rot.x, rot.y, rot.z]);
                }
                UnitKind::Planar => {
                    self.disp[d] = q[i] - c[0];
                    self.disp[d + 1] = q[i + 1] - c[1];
                    let theta = q[i + 3].atan2(q[i + 2]);
                    let dt = theta - c[5];
                    // The same angle, without letting rapier's coordinate wind up.
                    self.disp[d + 2] = dt.sin().atan2(dt.cos());
                }
            }
        }
        mb.apply_displacements(&self.disp);
        {
            let mut gv = mb.generalized_velocity_mut();
            for u in &self.units {
                let (v, d) = (u.v0, u.dof);
                match u.kind {
                    UnitKind::Revolute | UnitKind::Prismatic => gv[d] = qd[v],
                    UnitKind::Floating => {
                        let r =
                            DQuat::from_xyzw(q[u.q0 + 3], q[u.q0 + 4], q[u.q0 + 5], q[u.q0 + 6])
                                .normalize();
                        let lin = r * DVec3::new(qd[v], qd[v + 1], qd[v + 2]);
                        let ang = r * DVec3::new(qd[v + 3], qd[v + 4], qd[v + 5]);
                        for (a, x) in [lin.x, lin.y, lin.z, ang.x, ang.y, ang.z]
                            .into_iter()
                            .enumerate()
                        {
                            gv[d + a] = x;
                        }
                    }
                    UnitKind::Spherical => {
                        let r = DQuat::from_xyzw(q[u.q0], q[u.q0 + 1], q[u.q0 + 2], q[u.q0 + 3])
                            .normalize();
                        let ang = r * DVec3::new(qd[v], qd[v + 1], qd[v + 2]);
                        for (a, x) in [ang.x, ang.y, ang.z].into_iter().enumerate() {
                            gv[d + a] = x;
                        }
                    }
                    UnitKind::Planar => {
                        let th = q[u.q0 + 3].atan2(q[u.q0 + 2]);
                        let (s, c) = th.sin_cos();
                        gv[d] = c * qd[v] - s * qd[v + 1];
                        gv[d + 1] = s * qd[v] + c * qd[v + 1];
                        gv[d + 2] = qd[v + 2];
                    }
                }
            }
        }
        mb.forward_kinematics(&self.world.bodies, false);
        mb.update_rigid_bodies(&mut self.world.bodies, true);
        self.read_back();
        Ok(())
    }

    /// Advances one step under joint torques `tau` (model order); an error names the
    /// first joint whose state has diverged after it ([`DIVERGED`]).
    pub fn step(&mut self, tau: &[f64]) -> Result<(), SimError> {
        Self::check("tau", tau, self.n, f64::MAX)?;
        self.tau.copy_from_slice(tau);
        self.advance()
    }

    /// Advances one step under joint torques `tau` and an external force `f` at the
    /// world point `p` of body `body` of `model` (the model this testbed was built
    /// from), applied as its generalized force `Jᵀ f` through the same torque pairs as
    /// the joint torques: rapier's own point forces on multibody links did not
    /// reproduce that mapping (see the crate documentation).
    pub fn step_with_force(
        &mut self,
        model: &Model,
        tau: &[f64],
        body: usize,
        f: Vector3<f64>,
        p: Vector3<f64>,
    ) -> Result<(), SimError> {
        Self::check("tau", tau, self.n, f64::MAX)?;
        if body >= self.n {
            return Err(SimError::Dimension {
                argument: "body",
                expected: self.n,
                actual: body,
            });
        }
        // Another model than this testbed was built from is refused here (the Data stamp).
        forward_kinematics(model, &mut self.data, &self.q)?;
        self.tau.copy_from_slice(tau);
        for &k in model.support(body) {
            self.tau[k] += self.data.joint_subspace(k).linear_at(&p).dot(&f);
        }
        self.advance()
    }

    /// One rapier step under `self.tau`. Each joint's generalized force is applied as a
    /// wrench on its child — force `R f` at the child frame's origin `o`, moment `R t`
    /// (`f`, `t` in the child frame: the joint axis' component for one-axis joints, the
    /// free-flyer's or planar joint's `τ` itself, a spherical joint's `τ` as `t`) — and the opposite wrench on its
    /// parent: the pair's generalized force is `τ` on the joint and zero on every other.
    fn advance(&mut self) -> Result<(), SimError> {
        for h in self
            .units
            .iter()
            .map(|u| &u.body)
            .chain(std::iter::once(&self.base))
        {
            if let Some(rb) = self.world.bodies.get_mut(*h) {
                rb.reset_forces(false);
                rb.reset_torques(false);
            }
        }
        for u in &self.units {
            let t = &self.tau[u.v0..u.v0 + u.joint.nv()];
            let (f, m) = match u.kind {
                UnitKind::Revolute => (DVec3::ZERO, DVec3::new(0.0, 0.0, t[0])),
                UnitKind::Prismatic => (DVec3::new(0.0, 0.0, t[0]), DVec3::ZERO),
                UnitKind::Floating => (DVec3::new(t[0], t[1], t[2]), DVec3::new(t[3], t[4], t[5])),
                UnitKind::Planar => (DVec3::new(t[0], t[1], 0.0), DVec3::new(0.0, 0.0, t[2])),
                UnitKind::Spherical => (DVec3::ZERO, DVec3::new(t[0], t[1], t[2])),
            };
            let rb = &self.world.bodies[u.body];
            let pose = *rb.position();
            let (f, m) = (pose.rotation * f, pose.rotation * m);
            let com = pose * u.com;
            // The wrench (f at o, m) as a force at the centre of mass and a moment.
            let m_c = m + (pose.translation - com).cross(f);
            let child = &mut self.world.bodies[u.body];
            child.add_force(f, true);
            child.add_torque(m_c, true);
            if let Some(p) = u.parent {
                // (−f at o, −m) as a force at the parent's centre of mass and a moment.
                // The centres of mass are the model's: rapier's own `center_of_mass()`
                // is the body origin until its first step has applied the additional
                // mass properties.
                let parent = &mut self.world.bodies[self.units[p].body];
                let c_p = *parent.position() * self.units[p].com;
                parent.add_force(-f, true);
                parent.add_torque(-m - (pose.translation - c_p).cross(f), true);
            }
        }
        self.world.step();
        self.time += self.dt();
        self.read_back();
        self.read_contacts();
        let out_of_range = |x: f64| x.is_nan() || x.abs() > DIVERGED;
        let bad = self.units.iter().find(|u| {
            self.q[u.q0..u.q0 + u.joint.nq()]
                .iter()
                .any(|&x| out_of_range(x))
                || self.qd[u.v0..u.v0 + u.joint.nv()]
                    .iter()
                    .any(|&x| out_of_range(x))
        });
        if let Some(u) = bad {
            return Err(SimError::Diverged {
                joint: self.model.velocity_name(u.v0).to_string(),
                time: self.time,
            });
        }
        Ok(())
    }
}
