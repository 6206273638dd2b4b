//! Planner settings: weights (model/docs/MODEL.md §8 defaults), thresholds and each strategy's options.
//!
//! Every field has a default, so `{}` is a valid settings document; an unknown field is an error
//! (a misspelt weight must not silently fall back to its default).

use serde::{Deserialize, Serialize};

use crate::error::{Document, ModelError, Result};

/// Weights c1..c6 of the aggregated cost φ = Σ c_k φ_k.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields, default)]
#[cfg_attr(feature = "openapi", schema(example = crate::examples::weights))]
pub struct Weights {
    /// Weight of φ1 (conditioning of A′).
    #[cfg_attr(feature = "openapi", schema(minimum = 0.0))]
    pub c1: f64,
    /// Weight of φ2 (distance to the workspace boundary).
    #[cfg_attr(feature = "openapi", schema(minimum = 0.0))]
    pub c2: f64,
    /// Weight of φ3 (carriage travel barrier).
    #[cfg_attr(feature = "openapi", schema(minimum = 0.0))]
    pub c3: f64,
    /// Weight of φ4 (carriage-to-platform distance).
    #[cfg_attr(feature = "openapi", schema(minimum = 0.0))]
    pub c4: f64,
    /// Weight of φ5 (dynamic index).
    #[cfg_attr(feature = "openapi", schema(minimum = 0.0))]
    pub c5: f64,
    /// Weight of φ6 (peak torque).
    #[cfg_attr(feature = "openapi", schema(minimum = 0.0))]
    pub c6: f64,
}

impl Default for Weights {
    fn default() -> Self {
        Weights {
            c1: 0.02,
            c2: 0.95,
            c3: 0.01,
            c4: 0.005,
            c5: 0.01,
            c6: 0.005,
        }
    }
}

impl Weights {
    /// As an array `[c1..c6]`.
    pub fn as_array(&self) -> [f64; 6] {
        [self.c1, self.c2, self.c3, self.c4, self.c5, self.c6]
    }
}

/// Options of the direct global strategy (global search, then local refinement).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields, default)]
#[cfg_attr(feature = "openapi", schema(example = crate::examples::direct_global))]
pub struct DirectGlobalOptions {
    /// Budget of full-task cost evaluations (global + local phases), 20 to 10 000 000.
    #[cfg_attr(feature = "openapi", schema(minimum = 20, maximum = 10_000_000))]
    pub max_evaluations: u64,
    /// Differential-evolution population size, 8 to 10 000.
    #[cfg_attr(feature = "openapi", schema(minimum = 8, maximum = 10_000))]
    pub population: usize,
    /// Differential-evolution generations at most, ≥ 1.
    #[cfg_attr(feature = "openapi", schema(minimum = 1))]
    pub generations: u64,
    /// Seed of the global phase (the search is deterministic for a given seed).
    pub seed: u64,
    /// Relative cost tolerance of the local refinement (projected BFGS) for convergence, > 0.
    #[cfg_attr(feature = "openapi", schema(exclusive_minimum = 0.0))]
    pub tolerance: f64,
    /// Coarse-to-fine: evaluate every `coarse_stride`-th sample in the global phase (1 = all),
    /// 1 to 1000.
    #[cfg_attr(feature = "openapi", schema(minimum = 1, maximum = 1000))]
    pub coarse_stride: usize,
}

impl Default for DirectGlobalOptions {
    fn default() -> Self {
        DirectGlobalOptions {
            max_evaluations: 1500,
            population: 24,
            generations: 40,
            seed: 1,
            tolerance: 1e-9,
            coarse_stride: 4,
        }
    }
}

/// Options of the local (gradient projection) scheme, also stage 1 of `two_stage`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields, default)]
#[cfg_attr(feature = "openapi", schema(example = crate::examples::local))]
pub struct LocalOptions {
    /// Largest carriage motion of one integration sub-step (m), > 0.
    #[cfg_attr(feature = "openapi", schema(exclusive_minimum = 0.0))]
    pub max_step: f64,
    /// Cap on sub-steps per sample period, 1 to 10 000 000: with `max_step` a rate limit on
    /// the carriages (at most `max_step` × this per sample); where it binds, the rest of that
    /// sample's flow is dropped. The default task needs at most 16.
    #[cfg_attr(feature = "openapi", schema(minimum = 1, maximum = 10_000_000))]
    pub max_substeps_per_sample: u64,
    /// Ignored since the local scheme's derivatives are exact (m); still validated, in (0, 0.01).
    #[cfg_attr(
        feature = "openapi",
        schema(exclusive_minimum = 0.0, exclusive_maximum = 0.01)
    )]
    pub gradient_step: f64,
    /// ζ(t₀) (m); default: the maximiser of φ_local at t₀ with the task at rest.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub zeta0: Option<[f64; 3]>,
    /// Sub-steps of the gradient ascent that finds ζ(t₀) when `zeta0` is absent, 1 to
    /// 10 000 000.
    #[cfg_attr(feature = "openapi", schema(minimum = 1, maximum = 10_000_000))]
    pub initial_ascent_steps: u64,
}

impl Default for LocalOptions {
    fn default() -> Self {
        LocalOptions {
            max_step: 2e-4,
            max_substeps_per_sample: 32,
            gradient_step: 1e-5,
            zeta0: None,
            initial_ascent_steps: 20000,
        }
    }
}

/// Options of stage 2 of `two_stage` (box-DDP).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields, default)]
#[cfg_attr(feature = "openapi", schema(example = crate::examples::ddp))]
pub struct DdpOptions {
    /// Iteration cap, 1 to 100 000.
    #[cfg_attr(feature = "openapi", schema(minimum = 1, maximum = 100_000))]
    pub max_iterations: u64,
    #[cfg_attr(feature = "openapi", schema(exclusive_minimum = 0.0))]
    /// Convergence: relative cost decrease below this and no active-set change, > 0.
    pub tolerance: f64,
}

impl Default for DdpOptions {
    fn default() -> Self {
        DdpOptions {
            max_iterations: 100,
            tolerance: 1e-12,
        }
    }
}

/// Which currents are checked against the drives' limits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum CurrentCheck {
    /// Mechanism + rotor-inertia parts (what the drive really supplies). Default.
    #[default]
    Total,
    /// Mechanism part only (the paper's model).
    Mechanism,
}

/// All settings of a plan or an evaluation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema), schema(as = Settings))]
#[serde(deny_unknown_fields, default)]
#[cfg_attr(feature = "openapi", schema(example = crate::examples::settings))]
pub struct SettingsSpec {
    /// Cost weights.
    pub weights: Weights,
    /// Gain c_H of the local scheme (ζ̇ = c_H ∇φ_local), > 0.
    #[cfg_attr(feature = "openapi", schema(exclusive_minimum = 0.0))]
    pub c_h: f64,
    /// Stage-2 tracking weight c_r (1/m²), > 0.
    #[cfg_attr(feature = "openapi", schema(exclusive_minimum = 0.0))]
    pub c_r: f64,
    /// Stage-2 acceleration weight c_a (s⁴/m²), ≥ 0.
    #[cfg_attr(feature = "openapi", schema(minimum = 0.0))]
    pub c_a: f64,
    /// Stage-2 jerk weight c_j (s⁶/m²), ≥ 0; 0 gives the paper's cost (with the end equalities).
    #[cfg_attr(feature = "openapi", schema(minimum = 0.0))]
    pub c_j: f64,
    /// κ(A′) above which a sample counts as parallel-singular, > 1.
    #[cfg_attr(feature = "openapi", schema(exclusive_minimum = 1.0))]
    pub max_condition: f64,
    /// |sin(βᵢ − θᵢ)| below which a sample counts as serial-singular, in [0, 1).
    #[cfg_attr(feature = "openapi", schema(minimum = 0.0, exclusive_maximum = 1.0))]
    pub min_serial_sine: f64,
    /// Which currents are checked against the drive limits.
    pub current_check: CurrentCheck,
    /// Whether the robot's friction currents (actuator `coulomb`, `viscous`;
    /// model/docs/MODEL.md §4) are part of the checked and plotted currents (the plan's
    /// `current_friction`). Default true; without friction in the robot it changes nothing.
    /// φ6 is the paper's torque metric either way.
    pub include_friction: bool,
    /// Direct global options.
    pub direct_global: DirectGlobalOptions,
    /// Local scheme options.
    pub local: LocalOptions,
    /// Stage-2 options.
    pub ddp: DdpOptions,
}

impl Default for SettingsSpec {
    fn default() -> Self {
        SettingsSpec {
            weights: Weights::default(),
            c_h: 25.0,
            c_r: 1.0,
            c_a: 0.003,
            c_j: 1e-5,
            max_condition: 1000.0,
            min_serial_sine: 1e-3,
            current_check: CurrentCheck::Total,
            include_friction: true,
            direct_global: DirectGlobalOptions::default(),
            local: LocalOptions::default(),
            ddp: DdpOptions::default(),
        }
    }
}

fn check(field: &str, v: f64, ok: bool, reason: &str) -> Result<()> {
    if v.is_finite() && ok {
        Ok(())
    } else {
        Err(Document::Settings.invalid(field, v, reason))
    }
}

impl SettingsSpec {
    /// Check every field; errors name the path (`weights.c2`, `local.max_step`). Only
    /// [`Settings::from_spec`] calls it.
    fn validate(&self) -> Result<()> {
        for (i, c) in self.weights.as_array().iter().enumerate() {
            check(
                &format!("weights.c{}", i + 1),
                *c,
                *c >= 0.0,
                "must be a finite number >= 0",
            )?;
        }
        check("c_h", self.c_h, self.c_h > 0.0, "must be > 0")?;
        check("c_r", self.c_r, self.c_r > 0.0, "must be > 0")?;
        check("c_a", self.c_a, self.c_a >= 0.0, "must be >= 0")?;
        check("c_j", self.c_j, self.c_j >= 0.0, "must be >= 0")?;
        check(
            "max_condition",
            self.max_condition,
            self.max_condition > 1.0,
            "must be > 1",
        )?;
        check(
            "min_serial_sine",
            self.min_serial_sine,
            (0.0..1.0).contains(&self.min_serial_sine),
            "must be in [0, 1)",
        )?;
        let d = &self.direct_global;
        if d.max_evaluations < 20 || d.max_evaluations > 10_000_000 {
            return Err(Document::Settings.invalid(
                "direct_global.max_evaluations",
                d.max_evaluations,
                "must be in [20, 10000000]",
            ));
        }
        if d.population < 8 || d.population > 10_000 {
            return Err(Document::Settings.invalid(
                "direct_global.population",
                d.population,
                "must be in [8, 10000]",
            ));
        }
        if d.generations < 1 {
            return Err(Document::Settings.invalid(
                "direct_global.generations",
                d.generations,
                "must be >= 1",
            ));
        }
        check(
            "direct_global.tolerance",
            d.tolerance,
            d.tolerance > 0.0,
            "must be > 0",
        )?;
        if d.coarse_stride < 1 || d.coarse_stride > 1000 {
            return Err(Document::Settings.invalid(
                "direct_global.coarse_stride",
                d.coarse_stride,
                "must be in [1, 1000]",
            ));
        }
        let l = &self.local;
        check(
            "local.max_step",
            l.max_step,
            l.max_step > 0.0,
            "must be > 0",
        )?;
        if l.max_substeps_per_sample < 1 || l.max_substeps_per_sample > 10_000_000 {
            return Err(Document::Settings.invalid(
                "local.max_substeps_per_sample",
                l.max_substeps_per_sample,
                "must be in [1, 10000000]",
            ));
        }
        check(
            "local.gradient_step",
            l.gradient_step,
            l.gradient_step > 0.0 && l.gradient_step < 1e-2,
            "must be in (0, 0.01)",
        )?;
        if let Some(z) = l.zeta0 {
            for (i, v) in z.iter().enumerate() {
                check(
                    &format!("local.zeta0[{i}]"),
                    *v,
                    true,
                    "must be a finite number",
                )?;
            }
        }
        if l.initial_ascent_steps < 1 || l.initial_ascent_steps > 10_000_000 {
            return Err(Document::Settings.invalid(
                "local.initial_ascent_steps",
                l.initial_ascent_steps,
                "must be in [1, 10000000]",
            ));
        }
        if self.ddp.max_iterations < 1 || self.ddp.max_iterations > 100_000 {
            return Err(Document::Settings.invalid(
                "ddp.max_iterations",
                self.ddp.max_iterations,
                "must be in [1, 100000]",
            ));
        }
        check(
            "ddp.tolerance",
            self.ddp.tolerance,
            self.ddp.tolerance > 0.0,
            "must be > 0",
        )?;
        Ok(())
    }
}

/// Validated settings: a [`SettingsSpec`] whose every field has been checked, once. Only
/// [`Settings::from_spec`], [`Settings::from_json`] and [`Settings::default`] make one, so
/// [`crate::plan()`], [`crate::evaluate()`] and the strategies take it without checking again.
/// The fields are read through `Deref` (`settings.weights.c1`, `settings.ddp.max_iterations`);
/// it serializes as its spec.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(transparent)]
pub struct Settings(SettingsSpec);

impl Settings {
    /// Validate a spec. Errors are [`Document::Settings`] errors naming the field path
    /// (`weights.c2`, `local.max_step`), the value and the limit.
    pub fn from_spec(spec: SettingsSpec) -> Result<Settings> {
        spec.validate()?;
        Ok(Settings(spec))
    }

    /// Parse and validate JSON text.
    pub fn from_json(text: &str) -> Result<Settings> {
        Settings::from_spec(crate::parse_document(Document::Settings, text)?)
    }

    /// The validated spec.
    pub fn spec(&self) -> &SettingsSpec {
        &self.0
    }

    /// The validated spec, by value (to edit and validate again).
    pub fn into_spec(self) -> SettingsSpec {
        self.0
    }
}

/// model/docs/MODEL.md §8's defaults, which are valid (a unit test checks it).
impl Default for Settings {
    fn default() -> Self {
        Settings(SettingsSpec::default())
    }
}

impl std::ops::Deref for Settings {
    type Target = SettingsSpec;
    fn deref(&self) -> &SettingsSpec {
        &self.0
    }
}

impl TryFrom<SettingsSpec> for Settings {
    type Error = ModelError;
    fn try_from(spec: SettingsSpec) -> Result<Settings> {
        Settings::from_spec(spec)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_are_valid() {
        assert_eq!(
            Settings::from_spec(SettingsSpec::default()),
            Ok(Settings::default())
        );
    }
}
