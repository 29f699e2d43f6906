//! Exact serialisation for checkpoints: f64 values as their bit patterns (JSON has no inf or
//! NaN, and decimal round trips are not guaranteed everywhere) and xoshiro256++ generators as
//! their four state words. Use with `#[serde(with = "evojit_engine::exact::...")]`.

/// A slice of f64 as bit patterns.
pub mod f64_vec {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(v: &[f64], s: S) -> Result<S::Ok, S::Error> {
        v.iter().map(|x| x.to_bits()).collect::<Vec<u64>>().serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
        Ok(Vec::<u64>::deserialize(d)?.into_iter().map(f64::from_bits).collect())
    }
}

/// One f64 as its bit pattern.
pub mod f64_one {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        v.to_bits().serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(f64::from_bits(u64::deserialize(d)?))
    }
}

/// A xoshiro256++ generator as its four little-endian state words.
pub mod rng {
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(rng: &Xoshiro256PlusPlus, s: S) -> Result<S::Ok, S::Error> {
        let words: Vec<u64> = rng
            .state()
            .chunks_exact(8)
            .map(|c| u64::from_le_bytes(c.try_into().expect("8-byte chunk")))
            .collect();
        words.serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Xoshiro256PlusPlus, D::Error> {
        let words = <[u64; 4]>::deserialize(d)?;
        let mut seed = [0u8; 32];
        for (k, w) in words.iter().enumerate() {
            seed[8 * k..8 * k + 8].copy_from_slice(&w.to_le_bytes());
        }
        Ok(Xoshiro256PlusPlus::from_seed(seed))
    }
}
