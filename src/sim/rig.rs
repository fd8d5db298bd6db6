//! The single-wheel test rig (MODEL §4.13): one rigid wheel on virgin soil under a constant
//! vertical load, swept over slip. The request type is the input of the API's `wheel-curve`
//! process and of `tilth wheel`.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::model::{contact_soil, tire_constants};
use super::patch::{Patch, present};
use super::presets::SoilPreset;
use super::scenario::{Soil, SoilPatch};
use super::spec::PartSpec;
use super::validate::{Bound, Checker, Code, ValidationErrors};
use super::wheel_soil::{Quadrature, Rule, sinkage_at_load};

/// Most slip values one curve may have.
pub const MAX_POINTS: usize = 10_000;
const SLIP: Bound = Bound::closed(-1.0, 1.0);
/// Ranges of the request's numbers (the JSON Schema carries them too).
pub const RANGES: [(&str, Bound); 6] = [
    ("/radius_m", Bound::positive(2.0)),
    ("/width_m", Bound::positive(2.0)),
    ("/load_n", Bound::positive(1e6)),
    ("/slip_from", SLIP),
    ("/slip_to", SLIP),
    ("/slip_step", Bound::positive(2.0)),
];

/// A wheel-rig sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct WheelCurveRequest {
    /// The soil: a preset name or a patch.
    #[schema(value_type = PartSpec<SoilPreset, SoilPatch>)]
    pub soil: PartSpec<SoilPreset, SoilPatch>,
    /// Default: the study's robot tire, 0.3175 m.
    #[serde(default = "default_radius")]
    pub radius_m: f64,
    /// Default: 0.2032 m.
    #[serde(default = "default_width")]
    pub width_m: f64,
    /// Vertical load on the wheel. Default 1500 N.
    #[serde(default = "default_load")]
    pub load_n: f64,
    /// First slip of the sweep (−1…1). Default −0.3.
    #[serde(default = "default_from")]
    pub slip_from: f64,
    /// Last slip of the sweep (−1…1). Default 0.5.
    #[serde(default = "default_to")]
    pub slip_to: f64,
    /// Slip step. Default 0.05.
    #[serde(default = "default_step")]
    pub slip_step: f64,
    /// Contact quadrature. Default: the reference trapezoid rule (2 points per degree).
    #[serde(default = "default_quadrature", deserialize_with = "present_value")]
    pub quadrature: Quadrature,
}

fn present_value<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Quadrature, D::Error> {
    present(d).map(|q: Option<Quadrature>| q.unwrap_or(Quadrature::Trapezoid))
}
fn default_radius() -> f64 {
    0.3175
}
fn default_width() -> f64 {
    0.2032
}
fn default_load() -> f64 {
    1500.0
}
fn default_from() -> f64 {
    -0.3
}
fn default_to() -> f64 {
    0.5
}
fn default_step() -> f64 {
    0.05
}
fn default_quadrature() -> Quadrature {
    Quadrature::Trapezoid
}

/// One point of the curve; the numbers are absent where even the deepest contact cannot carry
/// the load (the wheel sinks).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct WheelPoint {
    /// Slip ratio (dimensionless; negative = skid).
    pub slip: f64,
    /// Depth of the wheel bottom below the surface.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sinkage_m: Option<f64>,
    /// Longitudinal force on the wheel (positive = forward).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub longitudinal_force_n: Option<f64>,
    /// Driving torque the soil resists (positive = resisting a driving wheel).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub torque_nm: Option<f64>,
    /// Vertical force carried (equals the load).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub vertical_force_n: Option<f64>,
}

/// The result of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct WheelCurve {
    pub soil: Soil,
    pub radius_m: f64,
    pub width_m: f64,
    pub load_n: f64,
    pub points: Vec<WheelPoint>,
}

/// A validated sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct ValidWheelCurve {
    request: WheelCurveRequest,
    soil: Soil,
    slips: Vec<f64>,
}

impl WheelCurveRequest {
    pub fn validate(&self) -> Result<ValidWheelCurve, ValidationErrors> {
        let mut c = Checker::default();
        let soil = match &self.soil {
            PartSpec::Preset(p) => Some(super::presets::soil(*p)),
            PartSpec::Patch(patch) => {
                let mut errors = Vec::new();
                let soil = match patch.preset {
                    Some(p) => {
                        let mut s = super::presets::soil(p);
                        patch.apply_to(&mut s);
                        Some(s)
                    }
                    None => patch.build("/soil", &mut errors),
                };
                c.errors.extend(errors);
                soil
            }
        };
        if let Some(s) = &soil {
            s.check(&mut c, "/soil");
        }
        let values = [
            self.radius_m,
            self.width_m,
            self.load_n,
            self.slip_from,
            self.slip_to,
            self.slip_step,
        ];
        let ok: Vec<bool> = RANGES
            .iter()
            .zip(values)
            .map(|(&(field, bound), v)| c.range(field, v, bound))
            .collect();
        let (from, to, step) = (ok[3], ok[4], ok[5]);
        let mut slips = Vec::new();
        if from && to && step {
            if self.slip_to < self.slip_from {
                c.fail(
                    "/slip_to",
                    Code::Inconsistent,
                    "must not be below /slip_from",
                );
            } else {
                let n =
                    ((self.slip_to - self.slip_from) / self.slip_step + 1e-9).floor() as usize + 1;
                if n > MAX_POINTS {
                    c.fail(
                        "/slip_step",
                        Code::TooLarge,
                        format!("gives {n} points; at most {MAX_POINTS} are allowed"),
                    );
                } else {
                    slips = (0..n)
                        .map(|i| self.slip_from + self.slip_step * i as f64)
                        .collect();
                }
            }
        }
        c.finish()?;
        Ok(ValidWheelCurve {
            request: self.clone(),
            soil: soil.expect("validated"),
            slips,
        })
    }
}

/// Sweeps the slip range: at each slip, the sinkage that carries the load and the forces there.
pub fn execute(v: &ValidWheelCurve) -> WheelCurve {
    let r = &v.request;
    let rule = Rule::new(r.quadrature, 2.0);
    let soil = contact_soil(&v.soil);
    let constants = tire_constants(&v.soil);
    let points = v
        .slips
        .iter()
        .map(|&s| {
            match sinkage_at_load(r.load_n, s, r.radius_m, r.width_m, &soil, &constants, &rule) {
                Some(p) => WheelPoint {
                    slip: s,
                    sinkage_m: Some(-p.sinkage_m),
                    longitudinal_force_n: Some(p.forces.f_sigma_x + p.forces.f_tau_x),
                    torque_nm: Some(p.forces.torque_nm),
                    vertical_force_n: Some(p.forces.f_sigma_z + p.forces.f_tau_z),
                },
                None => WheelPoint {
                    slip: s,
                    sinkage_m: None,
                    longitudinal_force_n: None,
                    torque_nm: None,
                    vertical_force_n: None,
                },
            }
        })
        .collect();
    WheelCurve {
        soil: v.soil.clone(),
        radius_m: r.radius_m,
        width_m: r.width_m,
        load_n: r.load_n,
        points,
    }
}
