//! The plant's rlib carries TwrPlant's own `#[no_mangle]` fmi2 functions, and this cdylib
//! defines the same names for TwrPlantMutant: a duplicate definition whenever the linker
//! pulls the plant's exporting object in (it does in release builds). The linker keeps
//! the first definition, and rustc passes this crate's own objects before the rlibs, so
//! every fmi2 function (and twrModelDescription) is the mutant's. (fmi2Instantiate of
//! the plant would refuse the mutant's guid: a mix-up cannot pass unnoticed.)

fn main() {
    println!("cargo:rustc-cdylib-link-arg=-Wl,--allow-multiple-definition");
}
