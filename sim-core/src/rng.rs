//! `SplitMix64`, the one deterministic generator of sim-core: the tactile sensor's noise and the
//! sweeps' random samples both draw from it, so their bits are the same on every target.

/// `SplitMix64`'s increment (the golden ratio in 64 bits).
const GAMMA: u64 = 0x9e37_79b9_7f4a_7c15;

/// `SplitMix64` (Steele, Lea and Flood 2014; Vigna's reference `splitmix64.c`): the output for
/// the generator's state `z` before its step, i.e. the state advances by the golden-ratio
/// increment and is then mixed. Calling it on `z`, `z + γ`, `z + 2γ`, … gives the reference
/// sequence; calling it on its own output gives a well-mixed hash of the input.
///
/// ```
/// // The reference sequence for the seed 1234567.
/// assert_eq!(sim_core::rng::splitmix64(1_234_567), 6_457_827_717_110_365_317);
/// ```
pub fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(GAMMA);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gives_the_reference_sequence() {
        // Vigna's splitmix64.c seeded with 1234567.
        let expected = [
            6_457_827_717_110_365_317_u64,
            3_203_168_211_198_807_973,
            9_817_491_932_198_370_423,
            4_593_380_528_125_082_431,
            16_408_922_859_458_223_821,
        ];
        let mut state = 1_234_567_u64;
        for want in expected {
            assert_eq!(splitmix64(state), want);
            state = state.wrapping_add(GAMMA);
        }
    }
}
