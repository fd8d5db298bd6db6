use std::process::ExitCode;

fn main() -> ExitCode {
    // A build for x86-64-v3 (.cargo/config.toml) would stop at its first AVX2 instruction on an
    // older processor; say so first.
    #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
    if !(std::arch::is_x86_feature_detected!("avx2")
        && std::arch::is_x86_feature_detected!("fma")
        && std::arch::is_x86_feature_detected!("bmi2"))
    {
        eprintln!(
            "tilth: this build needs an x86-64-v3 processor (AVX2, FMA, BMI2) and this one lacks \
             them; build for it with RUSTFLAGS=\"-C target-cpu=x86-64\" cargo build --release"
        );
        return ExitCode::from(2);
    }
    tilth::cli::main()
}
