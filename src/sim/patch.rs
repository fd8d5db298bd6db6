//! Patches: the typed "overrides" of a scenario part.
//!
//! Every part of a scenario (`Robot`, `Soil`, …) has a companion patch type (`RobotPatch`, …)
//! with the same fields, each optional. The merge rules, for every part and at every depth:
//! - a field that is absent keeps the value underneath (the preset's, or the layer before);
//! - a field that is given replaces it; lists (`tine_rows`, tables) are replaced whole;
//! - a nested object (`robot.motor`, `cycle.pre_cycle`) is itself a patch, merged field by field;
//! - `null` is allowed only on the fields that may be absent from a complete part (a measured
//!   motor map, a battery table, a description): it removes that value. On any other field
//!   `null` is an error, never a silent default.
//!
//! [`part!`] declares a part and its patch from one field list, so the two cannot drift apart.

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use super::validate::{Code, FieldError};

/// A patch of an optional field: leave it, remove it (`null`), or set it.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Nullable<T> {
    #[default]
    Keep,
    Clear,
    Set(T),
}

impl<T> Nullable<T> {
    pub fn is_keep(&self) -> bool {
        matches!(self, Nullable::Keep)
    }
}

impl<T: Clone> Nullable<T> {
    /// Applies this patch to an optional field.
    pub fn apply_to(&self, slot: &mut Option<T>) {
        match self {
            Nullable::Keep => {}
            Nullable::Clear => *slot = None,
            Nullable::Set(v) => *slot = Some(v.clone()),
        }
    }

    /// The patch that sets a field to `value` (absent when it is `None`).
    pub fn of(value: &Option<T>) -> Self {
        value.clone().map_or(Nullable::Keep, Nullable::Set)
    }
}

impl<'de, T: Deserialize<'de>> Deserialize<'de> for Nullable<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        // Called only when the key is present (absent keys take `Default`, i.e. Keep).
        Ok(Option::<T>::deserialize(d)?.map_or(Nullable::Clear, Nullable::Set))
    }
}

impl<T: Serialize> Serialize for Nullable<T> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Nullable::Set(v) => v.serialize(s),
            _ => s.serialize_none(),
        }
    }
}

/// Deserializes a present field of a patch; `null` is rejected by `T` itself.
pub fn present<'de, D: Deserializer<'de>, T: Deserialize<'de>>(
    d: D,
) -> Result<Option<T>, D::Error> {
    T::deserialize(d).map(Some)
}

/// A patch over a part `Target`.
pub trait Patch: Clone + Default {
    type Target: Clone;
    /// Overlays this patch onto `target`.
    fn apply_to(&self, target: &mut Self::Target);
    /// Builds a complete part from a patch that gives every required field; each missing field
    /// is reported under `pointer`.
    fn build(&self, pointer: &str, errors: &mut Vec<FieldError>) -> Option<Self::Target>;
    /// The patch that sets every field of `target`.
    fn of(target: &Self::Target) -> Self;
    /// Overlays another patch onto this one (`over` wins where it gives a field).
    fn overlay(&mut self, over: &Self);
}

pub(crate) fn missing(pointer: &str, field: &str, errors: &mut Vec<FieldError>) {
    errors.push(FieldError::new(
        format!("{pointer}/{field}"),
        Code::Required,
        "is required: this part has no preset to take it from",
    ));
}

/// Declares a scenario part and its patch type.
///
/// ```text
/// part! {
///     /// docs
///     pub struct Robot / RobotPatch {
///         preset: RobotPreset;                     // optional: the patch may name a preset
///         values { /// docs
///                  mass_kg: f64, … }          // replaced when given
///         nested { hitch: Hitch => HitchPatch, … }   // merged field by field
///         optional { table: BatteryTable, … }       // may be absent; `null` removes
///     }
/// }
/// ```
macro_rules! part {
    (
        $(#[$meta:meta])*
        pub struct $name:ident / $patch:ident {
            $( preset: $pt:ty; )?
            values { $( $(#[$vmeta:meta])* $v:ident : $vt:ty, )* }
            nested { $( $(#[$nmeta:meta])* $n:ident : $nt:ty => $np:ty, )* }
            optional { $( $(#[$ometa:meta])* $o:ident : $ot:ty, )* }
        }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize, utoipa::ToSchema)]
        #[serde(deny_unknown_fields)]
        pub struct $name {
            $( $(#[$vmeta])* pub $v: $vt, )*
            $( $(#[$nmeta])* pub $n: $nt, )*
            $( $(#[$ometa])*
               #[serde(default, skip_serializing_if = "Option::is_none")]
               pub $o: Option<$ot>, )*
        }

        #[doc = concat!("Overrides of [`", stringify!($name), "`]: every field optional (see `sim::patch` for the merge rules).")]
        #[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize, utoipa::ToSchema)]
        #[serde(deny_unknown_fields)]
        pub struct $patch {
            $( /// The preset these fields override; absent: the layer underneath (the scenario
               /// preset's part, or the part's default preset).
               #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "crate::sim::patch::present")]
               #[schema(value_type = $pt)]
               pub preset: Option<$pt>, )?
            $( $(#[$vmeta])*
               #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "crate::sim::patch::present")]
               #[schema(value_type = $vt)]
               pub $v: Option<$vt>, )*
            $( $(#[$nmeta])*
               #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "crate::sim::patch::present")]
               #[schema(value_type = $np)]
               pub $n: Option<$np>, )*
            $( $(#[$ometa])*
               #[serde(default, skip_serializing_if = "crate::sim::patch::Nullable::is_keep")]
               #[schema(value_type = Option<$ot>)]
               pub $o: crate::sim::patch::Nullable<$ot>, )*
        }

        impl crate::sim::patch::Patch for $patch {
            type Target = $name;

            fn apply_to(&self, t: &mut $name) {
                $( if let Some(v) = &self.$v { t.$v = v.clone(); } )*
                $( if let Some(p) = &self.$n { crate::sim::patch::Patch::apply_to(p, &mut t.$n); } )*
                $( self.$o.apply_to(&mut t.$o); )*
            }

            #[allow(unused_variables)]
            fn build(
                &self,
                pointer: &str,
                errors: &mut Vec<crate::sim::validate::FieldError>,
            ) -> Option<$name> {
                let before = errors.len();
                $( let $v = self.$v.clone();
                   if $v.is_none() { crate::sim::patch::missing(pointer, stringify!($v), errors); } )*
                $( let $n = match &self.$n {
                       Some(p) => crate::sim::patch::Patch::build(p, &format!("{pointer}/{}", stringify!($n)), errors),
                       None => { crate::sim::patch::missing(pointer, stringify!($n), errors); None }
                   }; )*
                if errors.len() > before {
                    return None;
                }
                Some($name {
                    $( $v: $v?, )*
                    $( $n: $n?, )*
                    $( $o: match &self.$o { crate::sim::patch::Nullable::Set(v) => Some(v.clone()), _ => None }, )*
                })
            }

            fn overlay(&mut self, over: &Self) {
                $( if over.preset.is_some() { let _: &Option<$pt> = &over.preset; self.preset = over.preset; } )?
                $( if over.$v.is_some() { self.$v = over.$v.clone(); } )*
                $( match (&mut self.$n, &over.$n) {
                       (Some(b), Some(o)) => crate::sim::patch::Patch::overlay(b, o),
                       (b, Some(o)) => *b = Some(o.clone()),
                       _ => {}
                   } )*
                $( if !over.$o.is_keep() { self.$o = over.$o.clone(); } )*
            }

            fn of(t: &$name) -> Self {
                $patch {
                    $( preset: None::<$pt>, )?
                    $( $v: Some(t.$v.clone()), )*
                    $( $n: Some(<$np as crate::sim::patch::Patch>::of(&t.$n)), )*
                    $( $o: crate::sim::patch::Nullable::of(&t.$o), )*
                }
            }
        }
    };
}

pub(crate) use part;
