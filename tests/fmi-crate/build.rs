//! Says when the cross-check with the `fmi` crate is not built (its bindgen needs libclang,
//! so it is the feature `fmi`: `tools/test` turns it on).

fn main() {
    if std::env::var_os("CARGO_FEATURE_FMI").is_none() {
        println!(
            "cargo:warning=the cross-check with the independent `fmi` crate was skipped: it needs \
             libclang for bindgen; run it with `cargo test -p twr-fmi-crate-check --features fmi` \
             and LIBCLANG_PATH set (tools/test does)"
        );
    }
}
