//! Scenarios as users write them: a [`ScenarioSpec`] names presets and patches them, e.g.
//! `{"robot": "rwd2", "soil": "clayey_loam", "implement": {"set_depth_m": 0.074}}`.
//!
//! Resolution, part by part, in layers (each layer is merged with the rules of `sim::patch`):
//! 1. the part's default preset, if it has one (`implement`: `paper_harrow`, `cycle`: `paper`;
//!    `robot` and `soil` have none and must be given);
//! 2. the part of the whole-scenario preset named by `preset`, if any;
//! 3. the user's part.
//!
//! A part given as a preset name, or as an object with `preset`, starts afresh from that preset;
//! an object without `preset` patches the layer underneath (or, with nothing underneath, must
//! give every field). The controller's traction-control slip limits default to the tabulated
//! ones of the preset robot on the preset soil (MODEL §1.5); `numerics` and `options` default to
//! tilth's.

use serde::de::{self, Deserializer, MapAccess, Visitor};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::patch::{Patch, present};
use super::presets::{self, CyclePreset, ImplementPreset, RobotPreset, ScenarioPreset, SoilPreset};
use super::scenario::*;
use super::validate::{Code, FieldError, ValidScenario, ValidationErrors};

/// A part of a scenario: a preset's name, or a patch (which may name its own preset).
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[serde(untagged)]
pub enum PartSpec<N, P> {
    Preset(N),
    Patch(P),
}

impl<'de, N: Deserialize<'de>, P: Deserialize<'de>> Deserialize<'de> for PartSpec<N, P> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct PartVisitor<N, P>(std::marker::PhantomData<(N, P)>);
        impl<'de, N: Deserialize<'de>, P: Deserialize<'de>> Visitor<'de> for PartVisitor<N, P> {
            type Value = PartSpec<N, P>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a preset name or an object of fields")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Self::Value, E> {
                N::deserialize(de::value::StrDeserializer::<E>::new(v)).map(PartSpec::Preset)
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Self::Value, A::Error> {
                P::deserialize(de::value::MapAccessDeserializer::new(map)).map(PartSpec::Patch)
            }
        }
        d.deserialize_any(PartVisitor(std::marker::PhantomData))
    }
}

/// A scenario as users write it: presets and patches (see the module docs for the rules).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ScenarioSpec {
    /// A whole-scenario preset the parts below are merged over.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "present"
    )]
    #[schema(value_type = ScenarioPreset)]
    pub preset: Option<ScenarioPreset>,
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "present"
    )]
    #[schema(value_type = PartSpec<RobotPreset, RobotPatch>)]
    pub robot: Option<PartSpec<RobotPreset, RobotPatch>>,
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "present"
    )]
    #[schema(value_type = PartSpec<SoilPreset, SoilPatch>)]
    pub soil: Option<PartSpec<SoilPreset, SoilPatch>>,
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "present"
    )]
    #[schema(value_type = PartSpec<ImplementPreset, ImplementPatch>)]
    pub implement: Option<PartSpec<ImplementPreset, ImplementPatch>>,
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "present"
    )]
    #[schema(value_type = PartSpec<CyclePreset, CyclePatch>)]
    pub cycle: Option<PartSpec<CyclePreset, CyclePatch>>,
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "present"
    )]
    #[schema(value_type = ControllerPatch)]
    pub controller: Option<ControllerPatch>,
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "present"
    )]
    #[schema(value_type = NumericsPatch)]
    pub numerics: Option<NumericsPatch>,
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "present"
    )]
    #[schema(value_type = ModelOptionsPatch)]
    pub options: Option<ModelOptionsPatch>,
}

/// A patch that may name the preset it starts from.
pub trait PresetPatch<N>: Patch {
    fn preset(&self) -> Option<N>;
    fn set_preset(&mut self, preset: N);
}

macro_rules! preset_patch {
    ($($patch:ty => $preset:ty),*) => {
        $(impl PresetPatch<$preset> for $patch {
            fn preset(&self) -> Option<$preset> {
                self.preset
            }
            fn set_preset(&mut self, preset: $preset) {
                self.preset = Some(preset);
            }
        })*
    };
}

/// The part as a patch to edit in place: a preset name becomes a patch of that preset, an
/// absent part an empty patch (which patches the layer underneath).
pub fn patch_mut<N: Copy, P: PresetPatch<N>>(part: &mut Option<PartSpec<N, P>>) -> &mut P {
    let patch = match part.take() {
        Some(PartSpec::Patch(p)) => p,
        Some(PartSpec::Preset(n)) => {
            let mut p = P::default();
            p.set_preset(n);
            p
        }
        None => P::default(),
    };
    match part.insert(PartSpec::Patch(patch)) {
        PartSpec::Patch(p) => p,
        PartSpec::Preset(_) => unreachable!("a patch was just inserted"),
    }
}
preset_patch!(RobotPatch => RobotPreset, SoilPatch => SoilPreset, ImplementPatch => ImplementPreset, CyclePatch => CyclePreset);

/// A resolved but not yet validated scenario, with the presets it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Resolved {
    pub scenario: Scenario,
    /// The robot's preset (`None`: given in full).
    pub robot: Option<RobotPreset>,
    pub soil: Option<SoilPreset>,
    /// Whether a layer set `controller.p_gain` explicitly.
    pub p_gain_given: bool,
}

impl ScenarioSpec {
    /// The spec that gives `scenario` explicitly, every field, no preset.
    pub fn explicit(scenario: &Scenario) -> ScenarioSpec {
        ScenarioSpec {
            preset: None,
            robot: Some(PartSpec::Patch(RobotPatch::of(&scenario.robot))),
            soil: Some(PartSpec::Patch(SoilPatch::of(&scenario.soil))),
            implement: Some(PartSpec::Patch(ImplementPatch::of(&scenario.implement))),
            cycle: Some(PartSpec::Patch(CyclePatch::of(&scenario.cycle))),
            controller: Some(ControllerPatch::of(&scenario.controller)),
            numerics: Some(NumericsPatch::of(&scenario.numerics)),
            options: Some(ModelOptionsPatch::of(&scenario.options)),
        }
    }

    /// Resolves presets and patches into a complete scenario (not yet validated); errors carry
    /// pointers relative to the spec (`/robot/mass_kg`).
    pub fn resolve(&self) -> Result<Resolved, ValidationErrors> {
        let base = self.preset.map(presets::scenario).unwrap_or_default();
        let layers = [&base, self];
        let mut errors = Vec::new();
        let robot = layered(
            layers.map(|l| l.robot.as_ref()),
            None,
            presets::robot,
            "/robot",
            &mut errors,
        );
        let soil = layered(
            layers.map(|l| l.soil.as_ref()),
            None,
            presets::soil,
            "/soil",
            &mut errors,
        );
        let implement = layered(
            layers.map(|l| l.implement.as_ref()),
            Some(ImplementPreset::PaperHarrow),
            presets::implement,
            "/implement",
            &mut errors,
        );
        let cycle = layered(
            layers.map(|l| l.cycle.as_ref()),
            Some(CyclePreset::Paper),
            presets::cycle,
            "/cycle",
            &mut errors,
        );
        let (robot_preset, soil_preset) = (
            robot.as_ref().and_then(|r| r.1),
            soil.as_ref().and_then(|s| s.1),
        );
        let limits = robot_preset
            .zip(soil_preset)
            .map(|(r, s)| presets::slip_limits(r, s));
        let mut controller_patch = presets::controller(limits);
        for l in layers {
            if let Some(p) = &l.controller {
                controller_patch.overlay(p);
            }
        }
        let mut controller_errors = Vec::new();
        let controller = controller_patch.build("/controller", &mut controller_errors);
        for mut e in controller_errors {
            if e.pointer.starts_with("/controller/slip_limit") {
                e.reason = "is required: the traction-control slip limits are tabulated only for a preset robot on a preset soil".into();
            }
            // Without a robot and a soil the missing limits would only repeat that error.
            if robot.is_some() && soil.is_some() {
                errors.push(e);
            }
        }
        let numerics = defaulted(layers.map(|l| l.numerics.as_ref()), presets::numerics());
        let options = defaulted(layers.map(|l| l.options.as_ref()), presets::options());
        let p_gain_given = layers
            .iter()
            .any(|l| l.controller.as_ref().is_some_and(|c| c.p_gain.is_some()));
        match (robot, soil, implement, cycle, controller, numerics, options) {
            (
                Some((robot, robot_preset)),
                Some((soil, soil_preset)),
                Some((implement, _)),
                Some((cycle, _)),
                Some(controller),
                numerics,
                options,
            ) if errors.is_empty() => Ok(Resolved {
                scenario: Scenario {
                    robot,
                    soil,
                    implement,
                    cycle,
                    controller,
                    numerics,
                    options,
                },
                robot: robot_preset,
                soil: soil_preset,
                p_gain_given,
            }),
            _ => Err(ValidationErrors { errors }),
        }
    }
}

/// A part with presets, resolved through its layers; returns it with the preset it started from.
fn layered<N: Copy, P: PresetPatch<N>>(
    layers: [Option<&PartSpec<N, P>>; 2],
    default: Option<N>,
    lookup: fn(N) -> P::Target,
    pointer: &str,
    errors: &mut Vec<FieldError>,
) -> Option<(P::Target, Option<N>)> {
    let mut current = default.map(|n| (lookup(n), Some(n)));
    for layer in layers.into_iter().flatten() {
        match layer {
            PartSpec::Preset(n) => current = Some((lookup(*n), Some(*n))),
            PartSpec::Patch(p) => match (p.preset(), current.as_mut()) {
                (Some(n), _) => {
                    let mut t = lookup(n);
                    p.apply_to(&mut t);
                    current = Some((t, Some(n)));
                }
                (None, Some((t, _))) => p.apply_to(t),
                (None, None) => current = p.build(pointer, errors).map(|t| (t, None)),
            },
        }
    }
    if current.is_none() && layers.iter().all(Option::is_none) {
        errors.push(FieldError::new(
            pointer,
            Code::Required,
            "is required: a preset name or an object of fields",
        ));
    }
    current
}

/// A part without presets: tilth's defaults, patched by each layer.
fn defaulted<P: Patch>(layers: [Option<&P>; 2], mut part: P::Target) -> P::Target {
    for p in layers.into_iter().flatten() {
        p.apply_to(&mut part);
    }
    part
}

/// Parses, resolves and validates a JSON scenario spec: the scenario it describes, ready to run.
pub fn resolve(value: &serde_json::Value) -> Result<ValidScenario, ValidationErrors> {
    let spec: ScenarioSpec = super::validate::parse(value)?;
    spec.resolve()?.scenario.validate()
}
