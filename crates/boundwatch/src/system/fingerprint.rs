//! A stable fingerprint of the parts of a [`Model`] that a verified gain depends on.
//!
//! A gain's verified numbers (Ao = A − L C with its error bound, ρ(|Ao|), and ρ(|Ao| + Γ_x)
//! with the network's interval gain Γ_x) are functions of A, ΔA, C and the network coupling
//! (the network's layers with their precision, H_y, H_u, h₀, B, the output clip and where the network's input comes
//! from). The fingerprint hashes exactly those, bit for bit: any change of an entry, a shape or
//! an activation changes it (up to 64-bit hash collisions, which only matter for deliberate
//! forgery, not for a gain mixed up with another model). The bounds (x0, u, w, v, d), E, ΔE and
//! ΔB are not part of it: no verified quantity depends on them, and the observer reads them from
//! the model it is built for.
//!
//! The hash is 64-bit FNV-1a over a fixed little-endian encoding (a tag per part, every length,
//! every f64 as its IEEE bits), so it is the same on every platform and every version of the
//! compiler and can be stored with a serialised gain.

use super::{Coupling, Model, NetworkInput};
use crate::network::{Activation, Precision};
use alloc::format;
use alloc::string::{String, ToString};
use core::fmt;
use nalgebra::DMatrix;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// The fingerprint of a model as a gain sees it: one hash of the plant (A, ΔA, C), one of the
/// network coupling. Serialised as two 16-digit hexadecimal strings (exact in every JSON reader).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct ModelFingerprint {
    /// FNV-1a of A, ΔA and C (shapes and bits).
    #[serde(serialize_with = "hex_out", deserialize_with = "hex_in")]
    pub plant: u64,
    /// FNV-1a of the network coupling (layers and their precision, H_y, H_u, h₀, B, clip, input source).
    #[serde(serialize_with = "hex_out", deserialize_with = "hex_in")]
    pub coupling: u64,
}

impl ModelFingerprint {
    /// The fingerprint of `model`.
    pub fn of(model: &Model) -> ModelFingerprint {
        let mut plant = Fnv::new(b"boundwatch plant v1");
        plant.matrix(&model.a);
        plant.matrix(&model.a_error);
        plant.matrix(&model.c);
        ModelFingerprint { plant: plant.finish(), coupling: coupling_hash(&model.coupling) }
    }

    /// What differs between `self` (the model a gain was verified for) and `other`, in words;
    /// None when they are equal.
    pub fn difference(&self, other: &ModelFingerprint) -> Option<String> {
        let plant = (self.plant != other.plant).then_some("A, ΔA or C");
        let coupling = (self.coupling != other.coupling)
            .then_some("the network coupling (network, H_y, H_u, h₀, B, clip or input source)");
        match (plant, coupling) {
            (None, None) => None,
            (Some(a), None) | (None, Some(a)) => Some(a.to_string()),
            (Some(a), Some(b)) => Some(format!("{a}, and {b}")),
        }
    }
}

impl fmt::Display for ModelFingerprint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:016x}-{:016x}", self.plant, self.coupling)
    }
}

fn coupling_hash(cp: &Coupling) -> u64 {
    let mut h = Fnv::new(b"boundwatch coupling v1");
    let layers = cp.network.layers();
    h.usize(layers.len());
    for (layer, precision) in layers.iter().zip(cp.network.layer_precisions()) {
        h.usize(match precision {
            Precision::F64 => 0,
            Precision::F32 => 1,
        });
        h.usize(layer.inputs);
        h.usize(layer.outputs);
        match layer.activation {
            Activation::Linear => h.usize(0),
            Activation::Relu => h.usize(1),
            Activation::Tanh => h.usize(2),
            Activation::Sigmoid => h.usize(3),
            Activation::LeakyRelu { slope } => {
                h.usize(4);
                h.f64(slope);
            }
            Activation::Clip { lower, upper } => {
                h.usize(5);
                h.f64(lower);
                h.f64(upper);
            }
        }
        h.slice(&layer.weights);
        h.slice(&layer.bias);
    }
    h.matrix(&cp.input_from_y);
    h.matrix(&cp.input_from_u);
    h.slice(&cp.input_offset);
    h.matrix(&cp.b);
    match cp.output_clip {
        None => h.usize(0),
        Some((lo, hi)) => {
            h.usize(1);
            h.f64(lo);
            h.f64(hi);
        }
    }
    h.usize(match cp.source {
        NetworkInput::StateInterval => 0,
        NetworkInput::Measurement => 1,
    });
    h.finish()
}

/// 64-bit FNV-1a (offset basis 0xcbf29ce484222325, prime 0x100000001b3).
struct Fnv(u64);

impl Fnv {
    fn new(tag: &[u8]) -> Fnv {
        let mut h = Fnv(0xcbf2_9ce4_8422_2325);
        h.usize(tag.len());
        h.bytes(tag);
        h
    }

    fn bytes(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    fn usize(&mut self, v: usize) {
        self.bytes(&(v as u64).to_le_bytes());
    }

    fn f64(&mut self, v: f64) {
        self.bytes(&v.to_bits().to_le_bytes());
    }

    fn slice(&mut self, values: &[f64]) {
        self.usize(values.len());
        values.iter().for_each(|&v| self.f64(v));
    }

    /// Shape, then the entries row by row.
    fn matrix(&mut self, m: &DMatrix<f64>) {
        self.usize(m.nrows());
        self.usize(m.ncols());
        for r in 0..m.nrows() {
            for c in 0..m.ncols() {
                self.f64(m[(r, c)]);
            }
        }
    }

    fn finish(self) -> u64 {
        self.0
    }
}

fn hex_out<S: Serializer>(v: &u64, s: S) -> core::result::Result<S::Ok, S::Error> {
    s.serialize_str(&format!("{v:016x}"))
}

fn hex_in<'de, D: Deserializer<'de>>(d: D) -> core::result::Result<u64, D::Error> {
    let text = String::deserialize(d)?;
    if text.len() != 16 {
        return Err(serde::de::Error::custom(format!("a fingerprint is 16 hexadecimal digits, got {text:?}")));
    }
    u64::from_str_radix(&text, 16)
        .map_err(|_| serde::de::Error::custom(format!("a fingerprint is 16 hexadecimal digits, got {text:?}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a_matches_its_published_test_vectors() {
        // FNV-1a 64 of "" and "a" (from the FNV reference page)
        let raw = |bytes: &[u8]| {
            let mut h = Fnv(0xcbf2_9ce4_8422_2325);
            h.bytes(bytes);
            h.finish()
        };
        assert_eq!(raw(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(raw(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(raw(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn fingerprints_serialise_as_exact_hex_and_refuse_other_text() {
        let f = ModelFingerprint { plant: u64::MAX, coupling: 1 };
        let text = serde_json::to_string(&f).unwrap();
        assert_eq!(text, r#"{"plant":"ffffffffffffffff","coupling":"0000000000000001"}"#);
        assert_eq!(serde_json::from_str::<ModelFingerprint>(&text).unwrap(), f);
        assert!(serde_json::from_str::<ModelFingerprint>(r#"{"plant":"12","coupling":"0000000000000001"}"#).is_err());
        assert!(serde_json::from_str::<ModelFingerprint>(
            r#"{"plant":"zzzzzzzzzzzzzzzz","coupling":"0000000000000001"}"#
        )
        .is_err());
        assert_eq!(f.to_string(), "ffffffffffffffff-0000000000000001");
    }
}
