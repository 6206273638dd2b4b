//! Robot description: the serialisable spec (`robot.default.json`) and the validated, immutable
//! [`Robot`] the solvers use (the pinocchio "Model" half of the Model/Data split).
//!
//! Every field is checked once here, so the hot loops can trust their inputs. An invalid field is
//! an error naming its path (`chains[1].link1.mass`), its value and the limit it breaks.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::error::{Document, Result};

/// Point-mass carriage (chain body j = 0).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "openapi", schema(example = crate::examples::carriage_body))]
pub struct CarriageBodySpec {
    /// Mass m0 (kg), > 0.
    pub mass: f64,
}

/// A link: mass, centre-of-mass distance from its first joint along the link, inertia about the CoM.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "openapi", schema(example = crate::examples::link))]
pub struct LinkSpec {
    /// Mass m (kg), > 0.
    pub mass: f64,
    /// Distance s of the centre of mass from the link's first joint (m), ≥ 0.
    pub com: f64,
    /// Inertia about the centre of mass (kg·m²), ≥ 0.
    pub inertia_cm: f64,
}

/// The platform (end-effector).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "openapi", schema(example = crate::examples::platform))]
pub struct PlatformSpec {
    /// Mass m_e (kg), > 0.
    pub mass: f64,
    /// Inertia I_e about its centroid (kg·m²), > 0.
    pub inertia: f64,
}

/// One actuator (motor + gearhead, and for a carriage the ball screw).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "openapi", schema(example = crate::examples::actuator))]
pub struct ActuatorSpec {
    /// Ball-screw lead K (m per turn), prismatic actuators only, > 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub screw_lead: Option<f64>,
    /// Gear ratio N (motor turns per output turn), > 0.
    pub gear_ratio: f64,
    /// Gearhead efficiency η in (0, 1].
    pub efficiency: f64,
    /// Motor torque constant k_t (N·m/A), > 0.
    pub torque_constant: f64,
    /// Rotor inertia (kg·m²), ≥ 0; absent = no rotor term.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotor_inertia: Option<f64>,
    /// Drive continuous current limit (A), > 0.
    pub current_continuous: f64,
    /// Drive peak current limit (A), ≥ `current_continuous`.
    pub current_peak: f64,
    /// Largest joint rate |q̇| the drive may be asked for (rad/s for θ, m/s for ζ: the motor's
    /// speed limit over the transmission), > 0; absent = no limit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "openapi", schema(exclusive_minimum = 0.0))]
    pub velocity_max: Option<f64>,
    /// Largest joint acceleration |q̈| (rad/s² for θ, m/s² for ζ), > 0; absent = no limit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "openapi", schema(exclusive_minimum = 0.0))]
    pub acceleration_max: Option<f64>,
    /// Coulomb friction as motor current (A), ≥ 0: the current term coulomb·tanh(q̇/v_s)
    /// (model/docs/MODEL.md §4); absent = 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "openapi", schema(minimum = 0.0))]
    pub coulomb: Option<f64>,
    /// Viscous friction as motor current per joint rate (A per rad/s for θ, A per m/s for ζ),
    /// ≥ 0: the current term viscous·q̇; absent = 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "openapi", schema(minimum = 0.0))]
    pub viscous: Option<f64>,
    /// Smoothing rate v_s of the Coulomb term (rad/s for θ, m/s for ζ), > 0; absent = the
    /// joint rate of one motor revolution per minute, (2π/60)/(N·2π/K) for a screw,
    /// (2π/60)/N for a revolute ([`DEFAULT_FRICTION_SMOOTHING_RPM`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "openapi", schema(exclusive_minimum = 0.0))]
    pub friction_smoothing: Option<f64>,
}

/// The motor speed (rpm) whose joint rate is the default smoothing rate v_s of the Coulomb
/// friction term: below about one motor rpm a gearhead's friction is not yet its sliding value.
pub const DEFAULT_FRICTION_SMOOTHING_RPM: f64 = 1.0;

/// One PRRR chain.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "openapi", schema(example = crate::examples::chain))]
pub struct ChainSpec {
    /// gᵢ: base-frame point where ζᵢ = 0 (m).
    pub guide_center: [f64; 2],
    /// γᵢ: guide direction (rad); Aᵢ = gᵢ + ζᵢ·u(γᵢ).
    pub guide_angle: f64,
    /// pᵢ: joint Cᵢ in the platform frame (m).
    pub platform_anchor: [f64; 2],
    /// Length of link 1, AᵢBᵢ (m), > 0.
    pub l2: f64,
    /// Length of link 2, BᵢCᵢ (m), > 0.
    pub l3: f64,
    /// Working mode σᵢ = +1 or −1.
    pub elbow: i32,
    /// Lower carriage travel limit (m).
    pub zeta_min: f64,
    /// Upper carriage travel limit (m), > `zeta_min`.
    pub zeta_max: f64,
    /// Carriage position when used as a 3RRR (m), within [zeta_min, zeta_max].
    pub zeta_lock: f64,
    /// Carriage body.
    pub carriage: CarriageBodySpec,
    /// Link 1 (pivot Aᵢ).
    pub link1: LinkSpec,
    /// Link 2 (pivot Bᵢ).
    pub link2: LinkSpec,
    /// Actuator of θᵢ.
    pub revolute_actuator: ActuatorSpec,
    /// Actuator of ζᵢ (with `screw_lead`).
    pub prismatic_actuator: ActuatorSpec,
}

/// A planar 3PRRR, as written in `robot.default.json` (model/docs/MODEL.md §1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "openapi", schema(example = crate::examples::robot))]
pub struct RobotSpec {
    /// A label, echoed in results.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// L_c (m) normalising A's third column in φ1; default √2·(mean |pᵢ|).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub characteristic_length: Option<f64>,
    /// The platform.
    pub platform: PlatformSpec,
    /// Exactly three chains.
    pub chains: Vec<ChainSpec>,
}

/// Validated actuator parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Actuator {
    /// Force→torque factor of the transmission before the gear: K/(2π) for a screw (m/rad), 1 for a revolute.
    pub transmission: f64,
    /// Output-coordinate → motor-angle factor: 2π/K (rad/m) for a screw, 1 for a revolute.
    pub to_rotor: f64,
    /// Gear ratio N.
    pub gear_ratio: f64,
    /// Efficiency η.
    pub efficiency: f64,
    /// Torque constant k_t (N·m/A).
    pub torque_constant: f64,
    /// Rotor inertia (kg·m²), 0 when not given.
    pub rotor_inertia: f64,
    /// Whether a rotor inertia was given.
    pub has_rotor: bool,
    /// Continuous current limit (A).
    pub current_continuous: f64,
    /// Peak current limit (A).
    pub current_peak: f64,
    /// Joint rate limit (rad/s or m/s), +∞ when not given.
    pub velocity_max: f64,
    /// Joint acceleration limit (rad/s² or m/s²), +∞ when not given.
    pub acceleration_max: f64,
    /// Coulomb friction current (A), 0 when not given.
    pub coulomb: f64,
    /// Viscous friction current per joint rate (A per rad/s or per m/s), 0 when not given.
    pub viscous: f64,
    /// Smoothing rate v_s of the Coulomb term (rad/s or m/s), > 0.
    pub friction_smoothing: f64,
}

impl Actuator {
    /// Whether this actuator has a friction term (coulomb or viscous non-zero).
    pub fn has_friction(&self) -> bool {
        self.coulomb != 0.0 || self.viscous != 0.0
    }

    /// Friction current (A) at joint rate `qd` (rad/s or m/s): coulomb·tanh(q̇/v_s) + viscous·q̇
    /// (model/docs/MODEL.md §4).
    #[inline]
    pub fn friction_current(&self, qd: f64) -> f64 {
        self.coulomb * (qd / self.friction_smoothing).tanh() + self.viscous * qd
    }
}

/// Validated link body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Link {
    /// Mass (kg).
    pub mass: f64,
    /// CoM distance from the pivot along the link (m).
    pub com: f64,
    /// Inertia about the pivot, I_cm + m s² (kg·m²).
    pub inertia_pivot: f64,
}

/// Validated chain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Chain {
    /// gᵢ (m).
    pub guide_center: Vector2<f64>,
    /// γᵢ (rad).
    pub guide_angle: f64,
    /// u(γᵢ).
    pub guide_dir: Vector2<f64>,
    /// pᵢ (m).
    pub anchor: Vector2<f64>,
    /// l2 (m).
    pub l2: f64,
    /// l3 (m).
    pub l3: f64,
    /// σᵢ as ±1.0.
    pub elbow: f64,
    /// ζ limits (m).
    pub zeta_min: f64,
    /// ζ limits (m).
    pub zeta_max: f64,
    /// 3RRR lock (m).
    pub zeta_lock: f64,
    /// Carriage mass (kg).
    pub carriage_mass: f64,
    /// Link 1.
    pub link1: Link,
    /// Link 2.
    pub link2: Link,
    /// θ actuator.
    pub revolute: Actuator,
    /// ζ actuator.
    pub prismatic: Actuator,
}

/// A validated, immutable 3PRRR. Build with [`Robot::from_spec`] or [`Robot::from_json`].
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    /// Label.
    pub name: Option<String>,
    /// L_c (m).
    pub characteristic_length: f64,
    /// Platform mass (kg).
    pub platform_mass: f64,
    /// Platform inertia about its centroid (kg·m²).
    pub platform_inertia: f64,
    /// The three chains.
    pub chains: [Chain; 3],
    spec: RobotSpec,
}

fn finite(field: &str, v: f64) -> Result<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(Document::Robot.invalid(field, v, "must be a finite number"))
    }
}

fn positive(field: &str, v: f64) -> Result<f64> {
    finite(field, v)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(Document::Robot.invalid(field, v, "must be > 0"))
    }
}

fn non_negative(field: &str, v: f64) -> Result<f64> {
    finite(field, v)?;
    if v >= 0.0 {
        Ok(v)
    } else {
        Err(Document::Robot.invalid(field, v, "must be >= 0"))
    }
}

fn actuator(path: &str, a: &ActuatorSpec, prismatic: bool) -> Result<Actuator> {
    let f = |name: &str| format!("{path}.{name}");
    let (transmission, to_rotor) = if prismatic {
        let k = match a.screw_lead {
            Some(k) => positive(&f("screw_lead"), k)?,
            None => {
                return Err(Document::Robot.invalid(
                    f("screw_lead"),
                    "missing",
                    "is required for a prismatic (ball-screw) actuator",
                ))
            }
        };
        (k / std::f64::consts::TAU, std::f64::consts::TAU / k)
    } else {
        if let Some(k) = a.screw_lead {
            return Err(Document::Robot.invalid(
                f("screw_lead"),
                k,
                "is only allowed on prismatic_actuator",
            ));
        }
        (1.0, 1.0)
    };
    positive(&f("gear_ratio"), a.gear_ratio)?;
    finite(&f("efficiency"), a.efficiency)?;
    if !(a.efficiency > 0.0 && a.efficiency <= 1.0) {
        return Err(Document::Robot.invalid(f("efficiency"), a.efficiency, "must be in (0, 1]"));
    }
    positive(&f("torque_constant"), a.torque_constant)?;
    let rotor = match a.rotor_inertia {
        Some(j) => non_negative(&f("rotor_inertia"), j)?,
        None => 0.0,
    };
    positive(&f("current_continuous"), a.current_continuous)?;
    positive(&f("current_peak"), a.current_peak)?;
    if a.current_peak < a.current_continuous {
        return Err(Document::Robot.invalid(
            f("current_peak"),
            a.current_peak,
            format!("must be >= current_continuous ({})", a.current_continuous),
        ));
    }
    let limit = |name: &str, v: Option<f64>| -> Result<f64> {
        match v {
            Some(v) => positive(&f(name), v),
            None => Ok(f64::INFINITY),
        }
    };
    let velocity_max = limit("velocity_max", a.velocity_max)?;
    let acceleration_max = limit("acceleration_max", a.acceleration_max)?;
    let coulomb = match a.coulomb {
        Some(c) => non_negative(&f("coulomb"), c)?,
        None => 0.0,
    };
    let viscous = match a.viscous {
        Some(c) => non_negative(&f("viscous"), c)?,
        None => 0.0,
    };
    // one motor rpm at the joint: (2π/60 rad/s at the motor) / (N · to_rotor)
    let friction_smoothing = match a.friction_smoothing {
        Some(v) => positive(&f("friction_smoothing"), v)?,
        None => {
            DEFAULT_FRICTION_SMOOTHING_RPM * std::f64::consts::TAU
                / 60.0
                / (a.gear_ratio * to_rotor)
        }
    };
    Ok(Actuator {
        transmission,
        to_rotor,
        gear_ratio: a.gear_ratio,
        efficiency: a.efficiency,
        torque_constant: a.torque_constant,
        rotor_inertia: rotor,
        has_rotor: a.rotor_inertia.is_some(),
        current_continuous: a.current_continuous,
        current_peak: a.current_peak,
        velocity_max,
        acceleration_max,
        coulomb,
        viscous,
        friction_smoothing,
    })
}

fn link(path: &str, l: &LinkSpec, length: f64) -> Result<Link> {
    positive(&format!("{path}.mass"), l.mass)?;
    non_negative(&format!("{path}.com"), l.com)?;
    if l.com > length {
        return Err(Document::Robot.invalid(
            format!("{path}.com"),
            l.com,
            format!("must be <= the link length ({length})"),
        ));
    }
    non_negative(&format!("{path}.inertia_cm"), l.inertia_cm)?;
    Ok(Link {
        mass: l.mass,
        com: l.com,
        inertia_pivot: l.inertia_cm + l.mass * l.com * l.com,
    })
}

fn chain(i: usize, c: &ChainSpec) -> Result<Chain> {
    let p = format!("chains[{i}]");
    let f = |name: &str| format!("{p}.{name}");
    finite(&f("guide_center[0]"), c.guide_center[0])?;
    finite(&f("guide_center[1]"), c.guide_center[1])?;
    finite(&f("guide_angle"), c.guide_angle)?;
    finite(&f("platform_anchor[0]"), c.platform_anchor[0])?;
    finite(&f("platform_anchor[1]"), c.platform_anchor[1])?;
    positive(&f("l2"), c.l2)?;
    positive(&f("l3"), c.l3)?;
    if c.elbow != 1 && c.elbow != -1 {
        return Err(Document::Robot.invalid(f("elbow"), c.elbow, "must be +1 or -1"));
    }
    finite(&f("zeta_min"), c.zeta_min)?;
    finite(&f("zeta_max"), c.zeta_max)?;
    if c.zeta_min >= c.zeta_max {
        return Err(Document::Robot.invalid(
            f("zeta_min"),
            c.zeta_min,
            format!("must be < zeta_max ({})", c.zeta_max),
        ));
    }
    finite(&f("zeta_lock"), c.zeta_lock)?;
    if c.zeta_lock < c.zeta_min || c.zeta_lock > c.zeta_max {
        return Err(Document::Robot.invalid(
            f("zeta_lock"),
            c.zeta_lock,
            format!(
                "must lie in the carriage travel [{}, {}]",
                c.zeta_min, c.zeta_max
            ),
        ));
    }
    positive(&f("carriage.mass"), c.carriage.mass)?;
    let link1 = link(&f("link1"), &c.link1, c.l2)?;
    let link2 = link(&f("link2"), &c.link2, c.l3)?;
    let revolute = actuator(&f("revolute_actuator"), &c.revolute_actuator, false)?;
    let prismatic = actuator(&f("prismatic_actuator"), &c.prismatic_actuator, true)?;
    Ok(Chain {
        guide_center: Vector2::new(c.guide_center[0], c.guide_center[1]),
        guide_angle: c.guide_angle,
        guide_dir: Vector2::new(c.guide_angle.cos(), c.guide_angle.sin()),
        anchor: Vector2::new(c.platform_anchor[0], c.platform_anchor[1]),
        l2: c.l2,
        l3: c.l3,
        elbow: c.elbow as f64,
        zeta_min: c.zeta_min,
        zeta_max: c.zeta_max,
        zeta_lock: c.zeta_lock,
        carriage_mass: c.carriage.mass,
        link1,
        link2,
        revolute,
        prismatic,
    })
}

impl Robot {
    /// Validate a spec. Errors name the field path (`chains[2].l3`).
    pub fn from_spec(spec: RobotSpec) -> Result<Robot> {
        if spec.chains.len() != 3 {
            return Err(Document::Robot.invalid(
                "chains",
                format!("{} chains", spec.chains.len()),
                "a 3PRRR has exactly 3 chains",
            ));
        }
        positive("platform.mass", spec.platform.mass)?;
        positive("platform.inertia", spec.platform.inertia)?;
        let chains = [
            chain(0, &spec.chains[0])?,
            chain(1, &spec.chains[1])?,
            chain(2, &spec.chains[2])?,
        ];
        let mean_anchor = chains.iter().map(|c| c.anchor.norm()).sum::<f64>() / 3.0;
        let characteristic_length = match spec.characteristic_length {
            Some(l) => positive("characteristic_length", l)?,
            None if mean_anchor > 0.0 => std::f64::consts::SQRT_2 * mean_anchor,
            None => {
                return Err(Document::Robot.invalid(
                    "characteristic_length",
                    "missing",
                    "is required when every platform_anchor is at the centroid",
                ))
            }
        };
        Ok(Robot {
            name: spec.name.clone(),
            characteristic_length,
            platform_mass: spec.platform.mass,
            platform_inertia: spec.platform.inertia,
            chains,
            spec,
        })
    }

    /// Parse and validate JSON text. Parse errors carry the field path.
    pub fn from_json(text: &str) -> Result<Robot> {
        let spec: RobotSpec = crate::parse_document(Document::Robot, text)?;
        Robot::from_spec(spec)
    }

    /// Whether any actuator has a friction term (model/docs/MODEL.md §4).
    pub fn has_friction(&self) -> bool {
        self.chains
            .iter()
            .any(|c| c.revolute.has_friction() || c.prismatic.has_friction())
    }

    /// The actuator of input j (0..3: θ₁..θ₃, 3..6: ζ₁..ζ₃).
    pub fn actuator(&self, j: usize) -> &Actuator {
        if j < 3 {
            &self.chains[j].revolute
        } else {
            &self.chains[j - 3].prismatic
        }
    }

    /// The spec this robot was built from (for echoing and serialising).
    pub fn spec(&self) -> &RobotSpec {
        &self.spec
    }

    /// The default robot (the paper's prototype, `robot.default.json`).
    pub fn default_prototype() -> Robot {
        Robot::from_json(DEFAULT_ROBOT_JSON).expect("the embedded default robot is valid")
    }
}

/// The default robot, embedded (`../shared/spec/robot.default.json`).
pub const DEFAULT_ROBOT_JSON: &str = include_str!("../data/robot.default.json");
/// The default task, embedded (`../shared/spec/task.default.json`).
pub const DEFAULT_TASK_JSON: &str = include_str!("../data/task.default.json");
