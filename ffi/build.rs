//! Generates the comedilib bindings from the system header and links `libcomedi`.
//!
//! Only what `rtd::io::comedi` calls is allowlisted, so a change elsewhere in comedilib.h does not
//! change this crate's API. Needs `libcomedi-dev` (header and `libcomedi.so`) and `libclang-dev`.

use std::env;
use std::path::PathBuf;

/// Functions the backend and `rtd probe` call (the C-ABI test double implements the same set).
const FUNCTIONS: &[&str] = &[
    "comedi_open",
    "comedi_close",
    "comedi_errno",
    "comedi_strerror",
    "comedi_get_board_name",
    "comedi_get_driver_name",
    "comedi_get_n_subdevices",
    "comedi_get_subdevice_type",
    "comedi_get_subdevice_flags",
    "comedi_get_n_channels",
    "comedi_get_maxdata",
    "comedi_get_n_ranges",
    "comedi_get_range",
    "comedi_dio_config",
    "comedi_do_insnlist",
    "comedi_to_phys",
    "comedi_from_phys",
    "comedi_to_physical",
    "comedi_from_physical",
    "comedi_get_default_calibration_path",
    "comedi_parse_calibration_file",
    "comedi_cleanup_calibration",
    "comedi_get_softcal_converter",
];

/// Types named by those functions.
const TYPES: &[&str] = &[
    "comedi_t",
    "comedi_insn",
    "comedi_insnlist",
    "comedi_range",
    "comedi_polynomial_t",
    "comedi_calibration_t",
    "lsampl_t",
];

/// Constants: instruction codes, references, subdevice types and flags, units, directions.
const VARS: &[&str] = &[
    "INSN_READ",
    "INSN_WRITE",
    "INSN_BITS",
    "AREF_GROUND",
    "AREF_COMMON",
    "AREF_DIFF",
    "AREF_OTHER",
    "SDF_SOFT_CALIBRATED",
    "SDF_GROUND",
    "SDF_COMMON",
    "SDF_DIFF",
    "SDF_OTHER",
    "UNIT_volt",
    "UNIT_mA",
    "UNIT_none",
    "COMEDI_MAX_NUM_POLYNOMIAL_COEFFICIENTS",
];

const ENUMS: &[&str] = &[
    "comedi_subdevice_type",
    "comedi_io_direction",
    "comedi_conversion_direction",
];

fn main() {
    println!("cargo:rerun-if-changed=wrapper.h");
    println!("cargo:rerun-if-changed=build.rs");
    // comedilib.pc says `-L/usr/lib -lcomedi -lm`; /usr/lib is on the default linker path.
    println!("cargo:rustc-link-lib=dylib=comedi");

    let mut builder = bindgen::Builder::default()
        .header("wrapper.h")
        .parse_callbacks(Box::new(bindgen::CargoCallbacks::new()))
        .derive_default(true)
        .derive_debug(true)
        .derive_copy(true)
        .layout_tests(true)
        .constified_enum_module("comedi_subdevice_type")
        .constified_enum_module("comedi_io_direction")
        .constified_enum_module("comedi_conversion_direction");
    for f in FUNCTIONS {
        builder = builder.allowlist_function(f);
    }
    for t in TYPES {
        builder = builder.allowlist_type(t);
    }
    for v in VARS {
        builder = builder.allowlist_var(v);
    }
    for e in ENUMS {
        builder = builder.allowlist_type(e);
    }
    let bindings = builder
        .generate()
        .expect("bindgen could not read comedilib.h: install libcomedi-dev and libclang-dev");
    let out = PathBuf::from(env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    bindings
        .write_to_file(out.join("bindings.rs"))
        .expect("cannot write bindings.rs to OUT_DIR");
}
