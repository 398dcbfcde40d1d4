//! The driver's control in one strategy segment (paper Eq. 19): brake (z = −1),
//! coast (z = 0) or drive at full torque (z = 1). Files and the JSON keep the
//! paper's numbers; inside ecolap it is this enum, so no value outside the three
//! can exist.

use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// One strategy value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(i8)]
pub enum Action {
    /// z = −1: the regenerative (or hydraulic) brake.
    Brake = -1,
    /// z = 0: no torque.
    Coast = 0,
    /// z = 1: the maximum drive torque.
    Drive = 1,
}

impl Action {
    /// All three, in the paper's order of z.
    pub const ALL: [Action; 3] = [Action::Brake, Action::Coast, Action::Drive];

    /// The paper's z.
    #[inline]
    pub fn z(self) -> i8 {
        self as i8
    }

    /// The action of a paper z value (−1, 0 or 1).
    pub fn from_z(z: i8) -> Option<Self> {
        match z {
            -1 => Some(Action::Brake),
            0 => Some(Action::Coast),
            1 => Some(Action::Drive),
            _ => None,
        }
    }

    /// The action of a GA gene value (exactly −1.0, 0.0 or 1.0).
    pub fn from_value(x: f64) -> Option<Self> {
        if x == -1.0 {
            Some(Action::Brake)
        } else if x == 0.0 {
            Some(Action::Coast)
        } else if x == 1.0 {
            Some(Action::Drive)
        } else {
            None
        }
    }

    /// Reads a list of the paper's values (−1, 0, 1, as integers or floats): the
    /// one parser behind strategy files, scenario files and [`crate::sim::Strategy`].
    /// `Err(BadValue)` names the first element that is none of them.
    pub fn list_from_values<T: Copy + Into<f64>>(values: &[T]) -> Result<Vec<Self>, BadValue> {
        values
            .iter()
            .enumerate()
            .map(|(index, &v)| {
                let value = v.into();
                Self::from_value(value).ok_or(BadValue { index, value })
            })
            .collect()
    }

    /// The word a driver hears: "brake", "coast", "drive".
    pub fn verb(self) -> &'static str {
        match self {
            Action::Brake => "brake",
            Action::Coast => "coast",
            Action::Drive => "drive",
        }
    }
}

impl Serialize for Action {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_i8(self.z())
    }
}

impl<'de> Deserialize<'de> for Action {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let z = i64::deserialize(d)?;
        i8::try_from(z)
            .ok()
            .and_then(Action::from_z)
            .ok_or_else(|| serde::de::Error::custom(format!("expected -1, 0 or 1, found {z}")))
    }
}

/// An element of a list of actions that is not −1, 0 or 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BadValue {
    /// 0-based position in the list.
    pub index: usize,
    pub value: f64,
}

impl std::fmt::Display for BadValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "expected -1, 0 or 1, found {}", self.value)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_through_the_paper_values() {
        for a in Action::ALL {
            assert_eq!(Action::from_z(a.z()), Some(a));
            assert_eq!(Action::from_value(f64::from(a.z())), Some(a));
            let json = serde_json::to_string(&a).unwrap();
            assert_eq!(serde_json::from_str::<Action>(&json).unwrap(), a);
        }
        assert_eq!(Action::from_z(2), None);
        assert_eq!(
            Action::list_from_values(&[1i8, 0, -1]),
            Ok(vec![Action::Drive, Action::Coast, Action::Brake])
        );
        let bad = Action::list_from_values(&[1.0, 0.5]).unwrap_err();
        assert_eq!(
            (bad.index, bad.to_string().as_str()),
            (1, "expected -1, 0 or 1, found 0.5")
        );
        assert!(serde_json::from_str::<Action>("2").is_err());
        assert_eq!(
            serde_json::to_string(&vec![Action::Drive, Action::Brake]).unwrap(),
            "[1,-1]"
        );
    }
}
