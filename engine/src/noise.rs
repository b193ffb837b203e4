//! Seeded Gaussian noise for what the controllers see: ChaCha8 bits turned into normal
//! samples by the ziggurat method (Marsaglia & Tsang 2000, 128 layers), its tables and
//! slow paths computed with libm so that every platform draws the same numbers.

use crate::math::{Real, Vec3};
use rand_chacha::rand_core::block::BlockRngCore;
use rand_chacha::rand_core::{RngCore, SeedableRng};
use rand_chacha::{ChaCha8Core, ChaCha8Rng};

const LAYERS: usize = 128;
/// Start of the tail, and the area of each layer (Marsaglia & Tsang 2000).
const R: Real = 3.442619855899;
const V: Real = 9.91256303526217e-3;
const M1: Real = 2147483648.0; // 2³¹

/// Normal samples a source draws ahead at a time.
const AHEAD: usize = 48;

/// Deterministic standard-normal source. It draws its samples 48 at a time, in the
/// order they are then handed out: its generator feeds nothing else, so the stream is the
/// one drawn sample by sample (a tight loop over many draws runs faster than one per call).
#[derive(Clone)]
pub struct Gaussian {
    /// ChaCha8, its words taken in the order `ChaCha8Rng` hands them out (a 64-bit draw is
    /// two words, the first its low half).
    core: ChaCha8Core,
    words: Words,
    /// The next word of `words` to take.
    word: usize,
    ahead: [Real; AHEAD],
    next: usize,
}

/// The words of one ChaCha8 refill (four blocks).
type Words = <ChaCha8Core as BlockRngCore>::Results;
const WORDS: usize = 64;

impl core::fmt::Debug for Gaussian {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Gaussian").finish_non_exhaustive()
    }
}

/// The ziggurat's layers: each layer's acceptance bound on the 32-bit draw, its width per
/// unit of the draw and the density at its edge.
struct Ziggurat {
    kn: [u32; LAYERS],
    wn: [Real; LAYERS],
    fn_: [Real; LAYERS],
}

impl Ziggurat {
    fn new() -> Self {
        let mut kn = [0u32; LAYERS];
        let mut wn = [0.0; LAYERS];
        let mut fn_ = [0.0; LAYERS];
        let mut dn = R;
        let mut tn = dn;
        let q = V / libm::exp(-0.5 * dn * dn);
        kn[0] = ((dn / q) * M1) as u32;
        kn[1] = 0;
        wn[0] = q / M1;
        wn[LAYERS - 1] = dn / M1;
        fn_[0] = 1.0;
        fn_[LAYERS - 1] = libm::exp(-0.5 * dn * dn);
        for i in (1..LAYERS - 1).rev() {
            dn = libm::sqrt(-2.0 * libm::log(V / dn + libm::exp(-0.5 * dn * dn)));
            kn[i + 1] = ((dn / tn) * M1) as u32;
            tn = dn;
            fn_[i] = libm::exp(-0.5 * dn * dn);
            wn[i] = dn / M1;
        }
        Self { kn, wn, fn_ }
    }
}

/// One set of layers for every source (computed once, 2.5 KB): a source is its generator
/// alone, so many of them side by side (a sweep's lanes) share the cache.
static ZIGGURAT: std::sync::LazyLock<Ziggurat> = std::sync::LazyLock::new(Ziggurat::new);

impl Gaussian {
    /// A source seeded with `seed` (the stream of `ChaCha8Rng::seed_from_u64(seed)`).
    pub fn new(seed: u64) -> Self {
        let core = ChaCha8Core::seed_from_u64(seed);
        Self { core, words: Words::default(), word: WORDS, ahead: [0.0; AHEAD], next: AHEAD }
    }

    /// The generator's next word.
    #[inline(always)]
    fn next_u32(&mut self) -> u32 {
        if self.word == WORDS {
            self.refill();
        }
        let w = self.words.as_ref()[self.word];
        self.word += 1;
        w
    }

    fn refill(&mut self) {
        self.core.generate(&mut self.words);
        self.word = 0;
    }

    fn uniform(&mut self) -> Real {
        // 53 random bits in (0, 1], of a 64-bit draw: the first word its low half.
        let lo = u64::from(self.next_u32());
        let bits = (u64::from(self.next_u32()) << 32) | lo;
        ((bits >> 11) as Real + 1.0) * (1.0 / (1u64 << 53) as Real)
    }

    /// One N(0, 1) sample.
    #[inline]
    pub fn sample(&mut self) -> Real {
        if self.next == AHEAD {
            self.draw_ahead();
        }
        let x = self.ahead[self.next];
        self.next += 1;
        x
    }

    /// The next [`AHEAD`] samples of the stream: each word at hand that falls inside its
    /// layer is a sample (about 98.8 % of them, in a loop without the refill's test); a
    /// word outside goes on through the ziggurat's other paths.
    #[inline(never)]
    fn draw_ahead(&mut self) {
        let z: &Ziggurat = &ZIGGURAT;
        let mut k = 0;
        while k < AHEAD {
            if self.word == WORDS {
                self.refill();
            }
            let m = (WORDS - self.word).min(AHEAD - k);
            let words = &self.words.as_ref()[self.word..self.word + m];
            let out = &mut self.ahead[k..k + m];
            let mut took = 0;
            while took < m {
                let hz = words[took] as i32;
                let iz = (hz & (LAYERS as i32 - 1)) as usize;
                if hz.unsigned_abs() >= z.kn[iz] {
                    break;
                }
                out[took] = hz as Real * z.wn[iz];
                took += 1;
            }
            (self.word, k) = (self.word + took, k + took);
            if took < m {
                let hz = self.next_u32() as i32;
                self.ahead[k] = self.draw_from(z, hz);
                k += 1;
            }
        }
        self.next = 0;
    }

    /// The sample whose first word is `hz`: the ziggurat's draw (Marsaglia & Tsang 2000)
    /// from that word on.
    fn draw_from(&mut self, z: &Ziggurat, mut hz: i32) -> Real {
        loop {
            let iz = (hz & (LAYERS as i32 - 1)) as usize;
            let x = hz as Real * z.wn[iz];
            if hz.unsigned_abs() < z.kn[iz] {
                return x;
            }
            if iz == 0 {
                // The tail beyond R.
                loop {
                    let xt = -libm::log(self.uniform()) / R;
                    let y = -libm::log(self.uniform());
                    if y + y >= xt * xt {
                        return if hz > 0 { R + xt } else { -R - xt };
                    }
                }
            }
            let f = z.fn_[iz] + self.uniform() * (z.fn_[iz - 1] - z.fn_[iz]);
            if f < libm::exp(-0.5 * x * x) {
                return x;
            }
            hz = self.next_u32() as i32;
        }
    }

    /// A vector of independent N(0, σ²) samples; no draw when σ = 0.
    #[inline(always)]
    pub fn vec3(&mut self, sigma: Real) -> Vec3 {
        if sigma == 0.0 {
            return Vec3::zeros();
        }
        let k = self.next;
        if k + 3 <= AHEAD {
            self.next = k + 3;
            let a = &self.ahead;
            return Vec3::new(a[k] * sigma, a[k + 1] * sigma, a[k + 2] * sigma);
        }
        Vec3::new(self.sample() * sigma, self.sample() * sigma, self.sample() * sigma)
    }
}

/// Three independent N(0, 1) samples that depend only on (`seed`, `stream`, `index`): no
/// state is carried from one draw to the next, so a sample can be drawn at any instant
/// from a shared reference (a logged accelerometer, drawn when the row is sampled). Box–
/// Muller on four 53-bit uniforms, the eight ChaCha8 words from position 8·`index` of
/// stream `stream` of `seed`, through libm.
pub fn indexed_normal3(seed: u64, stream: u64, index: u64) -> Vec3 {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    rng.set_word_pos(u128::from(index) * 8);
    let mut uniform = || ((rng.next_u64() >> 11) as Real + 1.0) * (1.0 / (1u64 << 53) as Real);
    let (u1, u2, u3, u4) = (uniform(), uniform(), uniform(), uniform());
    let tau = 2.0 * core::f64::consts::PI;
    let (r1, r2) = (libm::sqrt(-2.0 * libm::log(u1)), libm::sqrt(-2.0 * libm::log(u3)));
    let (s1, c1) = libm::sincos(tau * u2);
    Vec3::new(r1 * c1, r1 * s1, r2 * libm::cos(tau * u4))
}

/// The stream of [`indexed_normal3`] the logged accelerometer draws from.
pub const ACCELEROMETER_STREAM: u64 = 0xacce1;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaussian_moments_tails_and_determinism() {
        let mut g = Gaussian::new(7);
        let n = 200_000;
        let xs: Vec<Real> = (0..n).map(|_| g.sample()).collect();
        let mean = xs.iter().sum::<Real>() / n as Real;
        let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<Real>() / n as Real;
        let kurt = xs.iter().map(|x| (x - mean).powi(4)).sum::<Real>() / n as Real / (var * var);
        assert!(mean.abs() < 0.01 && (var - 1.0).abs() < 0.01, "{mean} {var}");
        assert!((kurt - 3.0).abs() < 0.05, "kurtosis {kurt}");
        // P(|x| > 2) = 4.55 %, P(|x| > 3.5) = 0.0465 % (the ziggurat's tail).
        let p2 = xs.iter().filter(|x| x.abs() > 2.0).count() as Real / n as Real;
        let p35 = xs.iter().filter(|x| x.abs() > 3.5).count() as Real / n as Real;
        assert!((p2 - 0.0455).abs() < 0.002, "{p2}");
        assert!((p35 - 4.65e-4).abs() < 1.5e-4, "{p35}");
        let mut h = Gaussian::new(7);
        assert_eq!(h.sample().to_bits(), xs[0].to_bits());
        let mut other = Gaussian::new(8);
        assert_ne!(other.sample().to_bits(), xs[0].to_bits());
    }

    /// The ziggurat drawn sample by sample from `ChaCha8Rng` itself (Marsaglia & Tsang
    /// 2000, as the source drew before it took the generator's words in blocks): the
    /// sample, and whether it took the slow paths (a wedge's test or the tail).
    fn one_by_one(rng: &mut ChaCha8Rng, z: &Ziggurat) -> (Real, bool) {
        let uniform = |rng: &mut ChaCha8Rng| ((rng.next_u64() >> 11) as Real + 1.0) * (1.0 / (1u64 << 53) as Real);
        loop {
            let hz = rng.next_u32() as i32;
            let iz = (hz & (LAYERS as i32 - 1)) as usize;
            let x = hz as Real * z.wn[iz];
            if hz.unsigned_abs() < z.kn[iz] {
                return (x, false);
            }
            if iz == 0 {
                loop {
                    let xt = -libm::log(uniform(rng)) / R;
                    let y = -libm::log(uniform(rng));
                    if y + y >= xt * xt {
                        return (if hz > 0 { R + xt } else { -R - xt }, true);
                    }
                }
            }
            let f = z.fn_[iz] + uniform(rng) * (z.fn_[iz - 1] - z.fn_[iz]);
            if f < libm::exp(-0.5 * x * x) {
                return (x, true);
            }
        }
    }

    /// Drawn ahead from the generator's words in blocks, the stream is the one drawn
    /// sample by sample from `ChaCha8Rng`, bit for bit, in any mix of single samples and
    /// vectors (across the ends of the samples drawn ahead and of the words' blocks, through
    /// the wedges and the tail).
    #[test]
    fn samples_drawn_ahead_are_the_generators_stream_in_order() {
        let z: &Ziggurat = &ZIGGURAT;
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let (expected, slow): (Vec<Real>, Vec<bool>) = (0..100_000).map(|_| one_by_one(&mut rng, z)).unzip();
        let tails = expected.iter().filter(|x| x.abs() > R).count();
        assert!(slow.iter().filter(|&&s| s).count() > 500 && tails > 10, "the slow paths are taken");
        let mut g = Gaussian::new(11);
        let mut got = Vec::new();
        for k in 0.. {
            if got.len() + 3 > expected.len() {
                break;
            }
            if k % 7 == 3 {
                got.push(g.sample());
            } else {
                let v = g.vec3(2.0);
                got.extend([v.x / 2.0, v.y / 2.0, v.z / 2.0]);
            }
            assert_eq!(g.vec3(0.0), Vec3::zeros(), "σ = 0 draws nothing");
        }
        assert!(got.len() + 3 > expected.len());
        for (i, (a, b)) in got.iter().zip(&expected).enumerate() {
            assert_eq!(a.to_bits(), b.to_bits(), "sample {i}");
        }
    }

    #[test]
    fn indexed_draws_are_normal_independent_and_repeatable() {
        let n = 60_000u64;
        let xs: Vec<Vec3> = (0..n).map(|i| indexed_normal3(3, ACCELEROMETER_STREAM, i)).collect();
        for k in 0..3 {
            let mean = xs.iter().map(|v| v[k]).sum::<Real>() / n as Real;
            let var = xs.iter().map(|v| (v[k] - mean).powi(2)).sum::<Real>() / n as Real;
            assert!(mean.abs() < 0.02 && (var - 1.0).abs() < 0.03, "{k}: {mean} {var}");
        }
        // Components and neighbouring indices uncorrelated.
        let corr = |a: &dyn Fn(usize) -> Real, b: &dyn Fn(usize) -> Real| {
            (0..n as usize - 1).map(|i| a(i) * b(i)).sum::<Real>() / (n - 1) as Real
        };
        assert!(corr(&|i| xs[i].x, &|i| xs[i].y).abs() < 0.02);
        assert!(corr(&|i| xs[i].z, &|i| xs[i + 1].z).abs() < 0.02);
        assert_eq!(indexed_normal3(3, ACCELEROMETER_STREAM, 77), xs[77]);
        assert_ne!(indexed_normal3(4, ACCELEROMETER_STREAM, 77), xs[77]);
    }
}
