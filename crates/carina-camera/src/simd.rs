//! The instruction sets the staged shader (`shade.rs`) is compiled for, chosen when a
//! frame is rendered. Its loops are written so that the compiler vectorizes them; compiled a
//! second time for AVX2 and a third for AVX-512 they run on wider vectors, and AVX-512 also
//! vectorizes the 64-bit hashes of the pixel streams and the texture. Every copy computes
//! the same IEEE operations in the same order (no fused multiply-add is formed from a separate
//! multiply and add), so all three give the same frames bit for bit (`tests/shader.rs`).

/// An instruction set the staged shader is compiled for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
pub enum Simd {
    /// The build target's own (SSE2 on x86-64).
    Baseline,
    /// AVX2 (x86-64).
    Avx2,
    /// AVX-512 F, DQ, VL and BW (x86-64).
    Avx512,
}

impl Simd {
    /// Every instruction set, from the narrowest.
    pub const ALL: [Simd; 3] = [Simd::Baseline, Simd::Avx2, Simd::Avx512];

    /// Whether this CPU runs code compiled for `self`.
    pub fn is_available(self) -> bool {
        match self {
            Simd::Baseline => true,
            #[cfg(target_arch = "x86_64")]
            Simd::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            Simd::Avx512 => {
                std::arch::is_x86_feature_detected!("avx512f")
                    && std::arch::is_x86_feature_detected!("avx512dq")
                    && std::arch::is_x86_feature_detected!("avx512vl")
                    && std::arch::is_x86_feature_detected!("avx512bw")
                    && std::arch::is_x86_feature_detected!("avx2")
            }
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The widest instruction set this CPU runs.
    pub fn detect() -> Simd {
        Simd::ALL
            .into_iter()
            .rev()
            .find(|s| s.is_available())
            .unwrap_or(Simd::Baseline)
    }

    /// Its name, as the bench and the errors print it.
    pub fn name(self) -> &'static str {
        match self {
            Simd::Baseline => "baseline",
            Simd::Avx2 => "avx2",
            Simd::Avx512 => "avx512",
        }
    }
}
