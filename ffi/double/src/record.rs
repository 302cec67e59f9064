//! What the double saw: every instruction list with its data, every DIO configuration, and the
//! opens and closes. Written as JSON to the file named by `COMEDI_DOUBLE_RECORD` on every
//! `comedi_close` and at process exit.

use serde::Serialize;

#[derive(Debug, Default, Serialize)]
pub struct Record {
    pub board: String,
    pub opens: u32,
    pub closes: u32,
    pub dio_config: Vec<DioConfig>,
    pub insnlists: Vec<ListRecord>,
}

#[derive(Debug, Serialize)]
pub struct DioConfig {
    pub subdevice: u32,
    pub channel: u32,
    pub direction: u32,
}

/// One `comedi_do_insnlist` call: what it returned (completed count, or −1) and its instructions,
/// with the data as written (outputs) or as returned (inputs).
#[derive(Debug, Serialize)]
pub struct ListRecord {
    pub returned: i32,
    pub insns: Vec<InsnRecord>,
}

#[derive(Debug, Serialize)]
pub struct InsnRecord {
    /// "read", "write", "bits", "config" or the numeric code.
    pub insn: String,
    pub subdevice: u32,
    pub channel: u32,
    pub range: u32,
    pub aref: u32,
    pub data: Vec<u32>,
}

impl Record {
    /// Writes the record to `$COMEDI_DOUBLE_RECORD` (if set); failures go to stderr, since the
    /// caller is C code that cannot take an error.
    pub fn dump(&self) {
        let Some(path) = std::env::var_os("COMEDI_DOUBLE_RECORD") else {
            return;
        };
        match serde_json::to_vec(self) {
            Ok(bytes) => {
                let tmp = std::path::PathBuf::from(format!("{}.tmp", path.to_string_lossy()));
                if let Err(e) =
                    std::fs::write(&tmp, bytes).and_then(|()| std::fs::rename(&tmp, &path))
                {
                    eprintln!(
                        "comedi-double: cannot write {}: {e}",
                        path.to_string_lossy()
                    );
                }
            }
            Err(e) => eprintln!("comedi-double: cannot serialise the record: {e}"),
        }
    }
}
