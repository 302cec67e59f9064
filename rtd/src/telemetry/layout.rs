//! The byte layout of the wire types, as data: the source of `include/flexarm_telemetry.h`, of
//! `python/flexarm/wire.py` ([`super::python_types`]) and of the layout tables in
//! `docs/telemetry.md`.
//!
//! Offsets come from `core::mem::offset_of!` on the real structs, so the generated header cannot
//! drift from the Rust definition; the tests `telemetry_header` regenerate both files and fail
//! when the checked-in copies differ (`FLEXARM_BLESS=1` rewrites them).

use super::sample::{
    COMMAND_TYPE_NAME, Command, CommandKind, EVENT_TYPE_NAME, Event, EventKind, LoopState, MAX_J,
    MAX_S, MAX_U, MAX_X, MAX_Y, N_ARGS, REASON_LEN, SAMPLE_TYPE_NAME, SAMPLE_VERSION, Sample,
};
use super::services::{SCHEMA_TEXT_LEN, SchemaText};
use std::fmt::Write as _;
use std::mem::{align_of, offset_of, size_of};

/// One field of a wire struct.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Field {
    pub name: &'static str,
    /// C element type (`uint32_t`, `double`, …).
    pub c_type: &'static str,
    /// Array length as a C expression, `None` for a scalar.
    pub dim: Option<&'static str>,
    /// Array length, 1 for a scalar.
    pub count: usize,
    pub offset: usize,
    pub size: usize,
    pub doc: &'static str,
}

/// One wire struct.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StructLayout {
    /// C name (`flexarm_sample`).
    pub c_name: &'static str,
    /// iceoryx2 type name.
    pub type_name: &'static str,
    pub size: usize,
    pub align: usize,
    pub fields: Vec<Field>,
}

fn elem_size(c_type: &str) -> usize {
    match c_type {
        "uint8_t" => 1,
        "uint32_t" => 4,
        "uint64_t" | "int64_t" | "double" => 8,
        other => panic!("no size for C type {other}"),
    }
}

macro_rules! field {
    ($t:ty, $f:ident, $c:literal, $doc:literal) => {
        Field {
            name: stringify!($f),
            c_type: $c,
            dim: None,
            count: 1,
            offset: offset_of!($t, $f),
            size: elem_size($c),
            doc: $doc,
        }
    };
    ($t:ty, $f:ident, $c:literal, [$dim:literal = $n:expr], $doc:literal) => {
        Field {
            name: stringify!($f),
            c_type: $c,
            dim: Some($dim),
            count: $n,
            offset: offset_of!($t, $f),
            size: elem_size($c) * $n,
            doc: $doc,
        }
    };
}

/// The layout of every wire struct, in header order.
pub fn structs() -> Vec<StructLayout> {
    vec![
        StructLayout {
            c_name: "flexarm_sample",
            type_name: SAMPLE_TYPE_NAME,
            size: size_of::<Sample>(),
            align: align_of::<Sample>(),
            fields: vec![
                field!(
                    Sample,
                    version,
                    "uint32_t",
                    "layout version, FLEXARM_SAMPLE_VERSION"
                ),
                field!(
                    Sample,
                    compute_ns,
                    "uint32_t",
                    "compute time of the cycle, ns"
                ),
                field!(
                    Sample,
                    seq,
                    "uint64_t",
                    "cycle number since arming; a gap = lost samples"
                ),
                field!(
                    Sample,
                    t_ns,
                    "uint64_t",
                    "deadline time since the first deadline, ns"
                ),
                field!(
                    Sample,
                    wakeup_latency_ns,
                    "int64_t",
                    "wake-up minus deadline, ns"
                ),
                field!(Sample, overruns, "uint64_t", "overruns since arming"),
                field!(Sample, fault, "uint32_t", "fault word, 0 = none"),
                field!(Sample, state, "uint8_t", "flexarm_state code"),
                field!(Sample, n_y, "uint8_t", "valid entries of y"),
                field!(Sample, n_u, "uint8_t", "valid entries of u"),
                field!(Sample, n_x, "uint8_t", "valid entries of x_hat"),
                field!(
                    Sample,
                    n_j,
                    "uint8_t",
                    "joints: valid entries of reference, 2*n_j of y_c"
                ),
                field!(Sample, n_s, "uint8_t", "valid entries of sched"),
                field!(Sample, _pad, "uint8_t", ["6" = 6], "zero"),
                field!(
                    Sample,
                    reference,
                    "double",
                    ["FLEXARM_MAX_J" = MAX_J],
                    "reference per joint, rad"
                ),
                field!(
                    Sample,
                    y,
                    "double",
                    ["FLEXARM_MAX_Y" = MAX_Y],
                    "measurements, SI"
                ),
                field!(
                    Sample,
                    u,
                    "double",
                    ["FLEXARM_MAX_U" = MAX_U],
                    "inputs written, V"
                ),
                field!(
                    Sample,
                    x_hat,
                    "double",
                    ["FLEXARM_MAX_X" = MAX_X],
                    "estimated state after the data update"
                ),
                field!(
                    Sample,
                    y_c,
                    "double",
                    ["2 * FLEXARM_MAX_J" = 2 * MAX_J],
                    "controlled outputs: angles, then rates"
                ),
                field!(
                    Sample,
                    sched,
                    "double",
                    ["FLEXARM_MAX_S" = MAX_S],
                    "scheduling point"
                ),
                field!(Sample, payload_est, "double", "payload estimate, kg"),
                field!(
                    Sample,
                    payload_conf,
                    "double",
                    "confidence of payload_est, 0..1"
                ),
            ],
        },
        StructLayout {
            c_name: "flexarm_event",
            type_name: EVENT_TYPE_NAME,
            size: size_of::<Event>(),
            align: align_of::<Event>(),
            fields: vec![
                field!(Event, kind, "uint32_t", "flexarm_event_kind code"),
                field!(Event, fault, "uint32_t", "fault word at the event"),
                field!(Event, seq, "uint64_t", "telemetry seq at the event"),
                field!(
                    Event,
                    state,
                    "uint32_t",
                    "flexarm_state code after the event"
                ),
                field!(
                    Event,
                    command_id,
                    "uint32_t",
                    "id of the command answered, 0 if none"
                ),
                field!(
                    Event,
                    reason,
                    "uint8_t",
                    ["FLEXARM_REASON_LEN" = REASON_LEN],
                    "UTF-8 text, NUL-padded"
                ),
            ],
        },
        StructLayout {
            c_name: "flexarm_command",
            type_name: COMMAND_TYPE_NAME,
            size: size_of::<Command>(),
            align: align_of::<Command>(),
            fields: vec![
                field!(Command, kind, "uint32_t", "flexarm_command_kind code"),
                field!(
                    Command,
                    id,
                    "uint32_t",
                    "client's id, echoed in the answering event"
                ),
                field!(
                    Command,
                    args,
                    "double",
                    ["FLEXARM_N_ARGS" = N_ARGS],
                    "arguments; unused ones 0"
                ),
            ],
        },
        StructLayout {
            c_name: "flexarm_csv_header",
            type_name: "FlexarmCsvHeaderV1",
            size: size_of::<SchemaText>(),
            align: align_of::<SchemaText>(),
            fields: vec![
                field!(SchemaText, len, "uint32_t", "bytes of text used"),
                field!(SchemaText, _pad, "uint32_t", "zero"),
                field!(
                    SchemaText,
                    text,
                    "uint8_t",
                    ["FLEXARM_CSV_HEADER_LEN" = SCHEMA_TEXT_LEN],
                    "CSV header row, UTF-8"
                ),
            ],
        },
    ]
}

fn screaming(camel: &str) -> String {
    let mut s = String::new();
    for (i, ch) in camel.chars().enumerate() {
        if ch.is_uppercase() && i > 0 {
            s.push('_');
        }
        s.push(ch.to_ascii_uppercase());
    }
    s
}

/// A C enum: its name, the prefix of its constants, and (constant, code) pairs.
pub(super) type CEnum = (&'static str, &'static str, Vec<(String, u32)>);

/// The wire format's constants, with their C names.
pub(super) fn constants() -> [(&'static str, usize); 9] {
    [
        ("FLEXARM_SAMPLE_VERSION", SAMPLE_VERSION as usize),
        ("FLEXARM_MAX_Y", MAX_Y),
        ("FLEXARM_MAX_U", MAX_U),
        ("FLEXARM_MAX_X", MAX_X),
        ("FLEXARM_MAX_J", MAX_J),
        ("FLEXARM_MAX_S", MAX_S),
        ("FLEXARM_REASON_LEN", REASON_LEN),
        ("FLEXARM_N_ARGS", N_ARGS),
        ("FLEXARM_CSV_HEADER_LEN", SCHEMA_TEXT_LEN),
    ]
}

pub(super) fn enums() -> Vec<CEnum> {
    let states = (0..=255u8)
        .filter_map(LoopState::from_code)
        .map(|s| (screaming(&format!("{s:?}")), s as u32))
        .collect();
    let events = (0..=255u32)
        .filter_map(EventKind::from_code)
        .map(|k| (screaming(&format!("{k:?}")), k as u32))
        .collect();
    let commands = (0..=255u32)
        .filter_map(CommandKind::from_code)
        .map(|k| (screaming(&format!("{k:?}")), k as u32))
        .collect();
    vec![
        ("flexarm_state", "FLEXARM_STATE_", states),
        ("flexarm_event_kind", "FLEXARM_EVENT_", events),
        ("flexarm_command_kind", "FLEXARM_COMMAND_", commands),
    ]
}

/// The text of `include/flexarm_telemetry.h`.
pub fn c_header() -> String {
    let mut h = String::new();
    let w = &mut h;
    let _ = writeln!(
        w,
        "/* flexarm telemetry wire types for C and C++ subscribers of iceoryx2."
    );
    let _ = writeln!(
        w,
        " * GENERATED by rtd::telemetry::layout; do not edit. Regenerate with"
    );
    let _ = writeln!(
        w,
        " *   FLEXARM_BLESS=1 cargo test -p rtd --test telemetry_header"
    );
    let _ = writeln!(w, " * Layout and services: docs/telemetry.md. */");
    let _ = writeln!(
        w,
        "#ifndef FLEXARM_TELEMETRY_H\n#define FLEXARM_TELEMETRY_H\n"
    );
    let _ = writeln!(w, "#include <stddef.h>\n#include <stdint.h>\n");
    let _ = writeln!(
        w,
        "#ifdef __cplusplus\n#define FLEXARM_STATIC_ASSERT static_assert\n#define FLEXARM_ALIGNOF alignof\n#else\n#define FLEXARM_STATIC_ASSERT _Static_assert\n#define FLEXARM_ALIGNOF _Alignof\n#endif\n"
    );
    for (name, v) in constants() {
        let _ = writeln!(w, "#define {name} {v}");
    }
    let _ = writeln!(w);
    let _ = writeln!(
        w,
        "/* iceoryx2 type names: a subscriber must declare exactly these. */"
    );
    for s in structs() {
        let _ = writeln!(
            w,
            "#define {}_TYPE_NAME \"{}\"",
            s.c_name.to_ascii_uppercase(),
            s.type_name
        );
    }
    let _ = writeln!(w, "\n/* Services, with <rig> the daemon's rig name. */");
    for leaf in ["telemetry", "events", "command", "schema"] {
        let _ = writeln!(
            w,
            "#define FLEXARM_SERVICE_{}_FMT \"flexarm/%s/{leaf}\"",
            leaf.to_ascii_uppercase()
        );
    }
    for (name, prefix, values) in enums() {
        let _ = writeln!(w, "\nenum {name} {{");
        for (v, code) in values {
            let _ = writeln!(w, "    {prefix}{v} = {code},");
        }
        let _ = writeln!(w, "}};");
    }
    for s in structs() {
        let _ = writeln!(
            w,
            "\n/* iceoryx2 type \"{}\": {} bytes, aligned to {}. */",
            s.type_name, s.size, s.align
        );
        let _ = writeln!(w, "typedef struct {} {{", s.c_name);
        for f in &s.fields {
            let decl = match f.dim {
                Some(d) => format!("{} {}[{}];", f.c_type, f.name, d),
                None => format!("{} {};", f.c_type, f.name),
            };
            let _ = writeln!(w, "    {decl:<40} /* {:>4}: {} */", f.offset, f.doc);
        }
        let _ = writeln!(w, "}} {};", s.c_name);
        let _ = writeln!(
            w,
            "FLEXARM_STATIC_ASSERT(sizeof({0}) == {1}, \"{0}: size\");",
            s.c_name, s.size
        );
        let _ = writeln!(
            w,
            "FLEXARM_STATIC_ASSERT(FLEXARM_ALIGNOF({0}) == {1}, \"{0}: alignment\");",
            s.c_name, s.align
        );
        for f in &s.fields {
            let _ = writeln!(
                w,
                "FLEXARM_STATIC_ASSERT(offsetof({0}, {1}) == {2}, \"{0}.{1}: offset\");",
                s.c_name, f.name, f.offset
            );
        }
    }
    let _ = writeln!(w, "\n#endif /* FLEXARM_TELEMETRY_H */");
    h
}

/// The layout tables of `docs/telemetry.md` (Markdown), one per struct.
pub fn markdown_tables() -> String {
    let mut m = String::new();
    for s in structs() {
        let _ = writeln!(
            m,
            "### `{}` — iceoryx2 type `{}`, {} bytes, alignment {}\n",
            s.c_name, s.type_name, s.size, s.align
        );
        let _ = writeln!(
            m,
            "| field | offset | size | type | meaning |\n|---|---:|---:|---|---|"
        );
        for f in &s.fields {
            let ty = match f.dim {
                Some(_) => format!("{}[{}]", f.c_type, f.count),
                None => f.c_type.to_string(),
            };
            let _ = writeln!(
                m,
                "| `{}` | {} | {} | `{}` | {} |",
                f.name, f.offset, f.size, ty, f.doc
            );
        }
        let _ = writeln!(m);
    }
    m
}
