//! The bridge from a [`Model`] to a rapier multibody.
//!
//! * One rapier rigid body per model body (a moving joint's child link with every link
//!   fixed to it), with exactly the model's mass, centre of mass and inertia tensor (no
//!   colliders, so no mass from shapes and no contacts), placed in the model's internal
//!   body frame (joint axis along local `z`).
//! * One multibody joint per moving joint, in rapier's reduced coordinates
//!   (`MultibodyJointSet`): frame 1 is the model's fixed placement of the joint in the
//!   parent body, both frames rotated so that rapier's free `x` axis is the body `z`
//!   axis. Rapier's default angular joint damping (0.1) is switched off.
//! * Joint torques are applied as equal and opposite body torques on child and parent
//!   (revolute) or forces, the reaction at the child's centre of mass (prismatic): the
//!   generalized force of such a pair is exactly the joint torque.
//! * One solver iteration per step: the step is then semi-implicit Euler on rapier's
//!   own forward dynamics.

use nalgebra::{Matrix3, Vector3};
use opspace::{forward_kinematics, Data, Model};
use rapier3d_f64::glamx::{DMat3, DQuat, DVec3};
use rapier3d_f64::prelude::*;

/// Errors of the testbed.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum SimError {
    /// An error of the model side.
    Model(opspace::Error),
    /// A vector of the wrong length.
    Dimension {
        /// The argument.
        argument: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        actual: usize,
    },
    /// Rapier refused the structure.
    Build(String),
    /// The simulated state has left the representable range after a step (a joint
    /// position or velocity beyond ±[`DIVERGED`], or not finite).
    Diverged {
        /// The first such joint.
        joint: String,
        /// The simulated time of the step (s).
        time: f64,
    },
    /// An option out of its range (a time step, a duration, ...).
    Option {
        /// The option's name.
        name: &'static str,
        /// What is wrong with its value.
        reason: String,
    },
}

impl std::fmt::Display for SimError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SimError::Model(e) => write!(f, "{e}"),
            SimError::Dimension {
                argument,
                expected,
                actual,
            } => {
                write!(
                    f,
                    "argument '{argument}' has length {actual}, expected {expected}"
                )
            }
            SimError::Build(m) => write!(f, "cannot build the rapier multibody: {m}"),
            SimError::Option { name, reason } => write!(f, "option '{name}': {reason}"),
            SimError::Diverged { joint, time } => write!(
                f,
                "the simulation diverged at t = {time} s: joint '{joint}' is beyond ±{DIVERGED:e} or not finite"
            ),
        }
    }
}

impl std::error::Error for SimError {}

impl From<opspace::Error> for SimError {
    fn from(e: opspace::Error) -> Self {
        SimError::Model(e)
    }
}

/// A joint position (rad, m) or velocity (rad/s, m/s) beyond this means the simulated
/// motion has diverged ([`SimError::Diverged`]; a scenario's run stops there and says
/// so, `Series::diverged_at`). Rapier itself keeps integrating such states, or freezes.
pub const DIVERGED: f64 = 1e6;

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
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TestbedOptions {
    /// The time step (s), finite and positive; default 1 ms.
    pub dt: f64,
    /// Joint limits (default [`JointLimits::Free`]).
    pub limits: JointLimits,
}

impl Default for TestbedOptions {
    fn default() -> Self {
        Self {
            dt: 1e-3,
            limits: JointLimits::Free,
        }
    }
}

impl TestbedOptions {
    /// Free joints with time step `dt`.
    pub fn free(dt: f64) -> Self {
        Self {
            dt,
            limits: JointLimits::Free,
        }
    }

    /// Enforced joint limits with time step `dt`.
    pub fn with_limits(dt: f64) -> Self {
        Self {
            dt,
            limits: JointLimits::Enforced,
        }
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

/// The rapier world of one model.
pub struct Testbed {
    world: PhysicsWorld,
    n: usize,
    base: RigidBodyHandle,
    bodies: Vec<RigidBodyHandle>,
    parents: Vec<Option<usize>>,
    prismatic: Vec<bool>,
    /// Multibody link id of each model joint's body.
    links: Vec<usize>,
    /// Index of each model joint in the multibody's generalized coordinates.
    dof_index: Vec<usize>,
    /// A displacement of the generalized coordinates (`set_state`).
    disp: Vec<f64>,
    handle0: MultibodyJointHandle,
    time: f64,
    /// The joint torques of the current step, external forces included.
    tau: Vec<f64>,
    /// The joint positions and velocities read back after the last step.
    q: Vec<f64>,
    qd: Vec<f64>,
    /// The workspace of the model this testbed was built from (for `Jᵀ f`).
    data: Data,
    /// Joint names, for the errors.
    names: Vec<String>,
    /// Centre of mass of each body in its frame (the reaction point of prismatic joints).
    com: Vec<DVec3>,
}

impl Testbed {
    /// Builds the rapier multibody of `model` at `q = 0`.
    pub fn new(model: &Model, options: TestbedOptions) -> Result<Self, SimError> {
        let TestbedOptions { dt, limits } = options;
        check_time_step(dt)?;
        if let Some(j) = model.joints().iter().find(|j| j.kind.nv() > 1) {
            return Err(SimError::Build(format!(
                "joint '{}' is {}: the testbed simulates one-axis joints only",
                j.name,
                j.kind.as_str()
            )));
        }
        let with_limits = limits == JointLimits::Enforced;
        let n = model.dof();
        let mut world = PhysicsWorld::default();
        let g = model.gravity();
        world.gravity = v3(&g);
        world.integration_parameters.dt = dt;
        world.integration_parameters.num_solver_iterations = 1;
        let base = world.bodies.insert(RigidBodyBuilder::fixed().build());
        let mut data = Data::new(model);
        forward_kinematics(model, &mut data, &vec![0.0; n])?;
        // Rapier's free axis is x; the model's joint axis is the body z.
        let q_xz = DQuat::from_rotation_y(-std::f64::consts::FRAC_PI_2);
        let mut bodies = Vec::with_capacity(n);
        let mut parents = Vec::with_capacity(n);
        let mut prismatic = Vec::with_capacity(n);
        let mut joints = Vec::with_capacity(n);
        for k in 0..n {
            let li = model.body_inertia(k);
            let mprops = mass_properties(&li.com, li.mass, &li.inertia);
            let pose = Pose::from_parts(v3(data.body_position(k)), quat(data.body_rotation(k)));
            let rb = RigidBodyBuilder::dynamic()
                .pose(pose)
                .additional_mass_properties(mprops)
                .can_sleep(false)
                .build();
            let h = world.bodies.insert(rb);
            let parent = model.parent(k);
            let (tree_rot, tree_pos) = model.body_tree_placement(k);
            let frame1 = Pose::from_parts(v3(&tree_pos), quat(&tree_rot) * q_xz);
            let frame2 = Pose::from_parts(DVec3::ZERO, q_xz);
            let mask = if model.joints()[k].kind.is_prismatic() {
                JointAxesMask::LOCKED_PRISMATIC_AXES
            } else {
                JointAxesMask::LOCKED_REVOLUTE_AXES
            };
            let mut builder = GenericJointBuilder::new(mask)
                .local_frame1(frame1)
                .local_frame2(frame2);
            let lim = model.joints()[k].limits;
            if with_limits && lim.is_bounded() {
                let axis = if model.joints()[k].kind.is_prismatic() {
                    JointAxis::LinX
                } else {
                    JointAxis::AngX
                };
                builder = builder.limits(axis, [lim.lower, lim.upper]);
            }
            let joint = builder.build();
            let parent_handle = parent.map(|p| bodies[p]).unwrap_or(base);
            let jh = world
                .multibody_joints
                .insert(parent_handle, h, joint, true)
                .ok_or_else(|| {
                    SimError::Build(format!("joint '{}' was refused", model.joints()[k].name))
                })?;
            bodies.push(h);
            parents.push(parent);
            prismatic.push(model.joints()[k].kind.is_prismatic());
            joints.push(jh);
        }
        if n == 0 {
            return Err(SimError::Build("the model has no moving joint".into()));
        }
        let mut links = vec![0; n];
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
            for (k, jh) in joints.iter().enumerate() {
                links[k] = world
                    .multibody_joints
                    .get(*jh)
                    .map(|(_, id)| id)
                    .ok_or_else(|| SimError::Build("lost a link".into()))?;
            }
        }
        let dof_index: Vec<usize> = {
            let mb = world
                .multibody_joints
                .get_mut(joints[0])
                .ok_or_else(|| SimError::Build("lost the multibody".into()))?
                .0;
            let index: Vec<usize> = links.iter().map(|&l| Self::dof_index(mb, l)).collect();
            // The model's armature is rapier's (MuJoCo's) multibody armature: inertia
            // added to the joint's diagonal of the mass matrix, as in `A`.
            for (k, arm) in model.armature().enumerate() {
                mb.armature_mut()[index[k]] = arm;
            }
            index
        };
        let mut tb = Self {
            dof_index,
            disp: vec![0.0; n],
            world,
            n,
            base,
            bodies,
            parents,
            prismatic,
            links,
            handle0: joints[0],
            time: 0.0,
            tau: vec![0.0; n],
            q: vec![0.0; n],
            qd: vec![0.0; n],
            com: (0..n).map(|k| v3(&model.body_inertia(k).com)).collect(),
            data,
            names: model.joint_names().map(String::from).collect(),
        };
        tb.read_back();
        Ok(tb)
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.n
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The time step.
    pub fn dt(&self) -> f64 {
        self.world.integration_parameters.dt
    }

    fn check(argument: &'static str, x: &[f64], n: usize) -> Result<(), SimError> {
        if x.len() != n {
            return Err(SimError::Dimension {
                argument,
                expected: n,
                actual: x.len(),
            });
        }
        if let Some(index) = x.iter().position(|v| !v.is_finite()) {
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
    /// coordinate order (velocities: the multibody's generalized velocity; rigid-body
    /// velocities after a step are not used).
    fn read_back(&mut self) {
        let mb = self
            .world
            .multibody_joints
            .get(self.handle0)
            .expect("the testbed's multibody")
            .0;
        let gv = mb.generalized_velocity();
        for k in 0..self.n {
            let link = mb.link(self.links[k]).expect("a link of the multibody");
            let axis = if self.prismatic[k] { 0 } else { 3 };
            self.q[k] = link.joint().coords()[axis];
            self.qd[k] = gv[link.assembly_id()];
        }
    }

    /// Joint positions in the model's coordinate order, as of the last step.
    pub fn q(&self) -> &[f64] {
        &self.q
    }

    /// Joint velocities in the model's coordinate order, as of the last step.
    pub fn qd(&self) -> &[f64] {
        &self.qd
    }

    /// Sets the joint positions and velocities (model order).
    pub fn set_state(&mut self, q: &[f64], qd: &[f64]) -> Result<(), SimError> {
        Self::check("q", q, self.n)?;
        Self::check("qd", qd, self.n)?;
        let (mb, _) = self
            .world
            .multibody_joints
            .get_mut(self.handle0)
            .expect("the testbed's multibody");
        // Buffers sized at construction (the multibody has exactly n degrees of
        // freedom): no allocation.
        for k in 0..self.n {
            self.disp[self.dof_index[k]] = q[k] - self.q[k];
        }
        mb.apply_displacements(&self.disp);
        {
            let mut gv = mb.generalized_velocity_mut();
            for k in 0..self.n {
                gv[self.dof_index[k]] = qd[k];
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
        Self::check("tau", tau, self.n)?;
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
        Self::check("tau", tau, self.n)?;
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

    /// One rapier step under `self.tau`.
    fn advance(&mut self) -> Result<(), SimError> {
        for h in self.bodies.iter().chain(std::iter::once(&self.base)) {
            if let Some(rb) = self.world.bodies.get_mut(*h) {
                rb.reset_forces(false);
                rb.reset_torques(false);
            }
        }
        for k in 0..self.n {
            let rb = &self.world.bodies[self.bodies[k]];
            let axis = rb.position().rotation * DVec3::Z;
            let com = rb.position() * self.com[k];
            let t = self.tau[k];
            if self.prismatic[k] {
                self.world.bodies[self.bodies[k]].add_force(axis * t, true);
                if let Some(p) = self.parents[k] {
                    self.world.bodies[self.bodies[p]].add_force_at_point(-axis * t, com, true);
                }
            } else {
                self.world.bodies[self.bodies[k]].add_torque(axis * t, true);
                if let Some(p) = self.parents[k] {
                    self.world.bodies[self.bodies[p]].add_torque(-axis * t, true);
                }
            }
        }
        self.world.step();
        self.time += self.dt();
        self.read_back();
        let out_of_range = |x: f64| x.is_nan() || x.abs() > DIVERGED;
        if let Some(k) = (0..self.n).find(|&k| out_of_range(self.q[k]) || out_of_range(self.qd[k]))
        {
            return Err(SimError::Diverged {
                joint: self.names[k].clone(),
                time: self.time,
            });
        }
        Ok(())
    }
}
