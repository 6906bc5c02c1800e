//! Seeded randomness: one portable generator (xoshiro256++), so a seed gives the same numbers on
//! every machine and every run.

use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};

/// The generator every stochastic element uses.
pub type Rng = rand_xoshiro::Xoshiro256PlusPlus;

/// A generator from a seed.
pub fn rng(seed: u64) -> Rng {
    Rng::seed_from_u64(seed)
}

/// One standard normal sample.
#[inline]
pub fn normal(rng: &mut Rng) -> f64 {
    StandardNormal.sample(rng)
}

/// One uniform sample in [0, 1).
#[inline]
pub fn uniform(rng: &mut Rng) -> f64 {
    rand::RngExt::random::<f64>(rng)
}
