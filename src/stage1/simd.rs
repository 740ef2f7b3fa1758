//! Runtime SIMD dispatch for Stage 1's hot loops (the fused renderer's and
//! the noise's): one body, compiled twice, the wider version taken where the
//! CPU has it.

/// Defines `fn $name` running `$body` compiled for AVX2 when the CPU has it
/// (8-wide instead of 4-wide vectors; ~1.3x on these loops) and for the
/// baseline target otherwise, so the engine needs no `target-cpu` flags.
/// Results are bit-identical: without fast-math LLVM never contracts to FMA.
macro_rules! avx2_dispatch {
    ($(#[$doc:meta])* fn $name:ident($($arg:ident: $ty:ty),* $(,)?) $body:block) => {
        $(#[$doc])*
        fn $name($($arg: $ty),*) {
            #[inline(always)]
            fn body($($arg: $ty),*) $body

            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2")]
            fn avx2($($arg: $ty),*) {
                body($($arg),*)
            }

            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU supports AVX2, checked just above.
                return unsafe { avx2($($arg),*) };
            }
            body($($arg),*)
        }
    };
}
pub(super) use avx2_dispatch;
