//! The checkpoint file of `simulate` (`<out>/checkpoint.bin`): the engine's `Checkpoint` plus
//! what the command needs to resume (the model's fingerprint, the step, the samples already in
//! outputs.csv, the recorder's angle unwrapping), written atomically with a SHA-256 checksum.
//!
//! Layout: the line `FLEXCUT-CHECKPOINT 1`, a line with the byte length of the JSON header, the
//! header, the element histories one after another (their lengths are in the header), and the
//! 32-byte SHA-256 of everything before it.

use std::path::{Path, PathBuf};

use flexcut_dynamics::Checkpoint;
use flexcut_model::Model;
use sha2::{Digest, Sha256};

const MAGIC: &str = "FLEXCUT-CHECKPOINT 1\n";

/// Why a checkpoint file cannot be written or read.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointFileError {
    /// the file (or a file the model fingerprint reads) cannot be read or written
    /// a file cannot be read or written
    #[error(transparent)]
    Io(#[from] crate::FileError),
    /// the file cannot be written (its temporary is removed)
    #[error("{0}")]
    Write(flexcut_fxb::FxbError),
    /// the file is not a checkpoint, or damaged
    /// the file is not a checkpoint, or damaged
    #[error("{}: {what}; it cannot be resumed from (run again without resuming)", .path.display())]
    Invalid {
        /// the file
        path: PathBuf,
        /// what is wrong
        what: String,
    },
    /// the state holds a number JSON cannot carry
    #[error("cannot encode the checkpoint (a non-finite number in the state or the energy accounts): {0}")]
    Encode(String),
}

type Result<T> = std::result::Result<T, CheckpointFileError>;

/// The file name inside the output directory.
pub const FILE: &str = "checkpoint.bin";

/// What `simulate` adds to the engine's checkpoint.
#[derive(serde::Serialize, serde::Deserialize)]
pub struct Header {
    /// SHA-256 of the model file and of every super-element it loads (`fingerprint`)
    pub model_sha256: String,
    /// the model file of the run
    pub model: PathBuf,
    /// h of the run [s]
    pub step_s: f64,
    /// output samples in outputs.csv at the checkpoint (the header line not counted)
    pub samples: usize,
    /// the recorder's last joint angles (its 2 pi unwrapping) [rad]
    pub unwrap: Vec<Option<f64>>,
    /// the engine's checkpoint
    pub checkpoint: Checkpoint,
    /// byte length of each element's history (None: the element has none)
    pub histories: Vec<Option<usize>>,
}

/// SHA-256 over the model file and the super-element files its flexible bodies read: a
/// checkpoint of one machine is never continued with another.
pub fn fingerprint(path: &Path, model: &Model) -> Result<String> {
    let mut h = Sha256::new();
    let mut add = |p: &Path| -> Result<()> {
        let bytes = std::fs::read(p).map_err(|err| CheckpointFileError::Io(crate::FileError { what: "cannot read, to fingerprint the model,", path: p.to_path_buf(), err }))?;
        h.update((bytes.len() as u64).to_le_bytes());
        h.update(&bytes);
        Ok(())
    };
    add(path)?;
    for b in &model.bodies {
        if let Some(f) = b.flex() {
            add(Path::new(&f.file))?;
        }
    }
    Ok(format!("{:x}", h.finalize()))
}

/// Writes `header` (its checkpoint's histories taken out) to `path`, atomically.
pub fn write(path: &Path, mut header: Header) -> Result<()> {
    let blobs = std::mem::take(&mut header.checkpoint.histories);
    header.histories = blobs.iter().map(|b| b.as_ref().map(Vec::len)).collect();
    let json = serde_json::to_vec(&header).map_err(|e| CheckpointFileError::Encode(e.to_string()))?;
    let mut bytes = Vec::with_capacity(json.len() + blobs.iter().flatten().map(Vec::len).sum::<usize>() + 64);
    bytes.extend_from_slice(MAGIC.as_bytes());
    bytes.extend_from_slice(format!("{}\n", json.len()).as_bytes());
    bytes.extend_from_slice(&json);
    for b in blobs.iter().flatten() {
        bytes.extend_from_slice(b);
    }
    let sum = Sha256::digest(&bytes);
    bytes.extend_from_slice(&sum);
    flexcut_fe::write_atomic(path, &bytes).map_err(CheckpointFileError::Write)
}

/// Reads and verifies a checkpoint file (magic, checksum, lengths).
pub fn read(path: &Path) -> Result<Header> {
    let bytes = std::fs::read(path).map_err(|err| CheckpointFileError::Io(crate::FileError { what: "cannot read the checkpoint (a resumed run continues one that wrote checkpoints: see checkpoint_every)", path: path.to_path_buf(), err }))?;
    let bad = |what: String| CheckpointFileError::Invalid { path: path.to_path_buf(), what };
    if bytes.len() < MAGIC.len() + 32 || !bytes.starts_with(MAGIC.as_bytes()) {
        return Err(bad("not a flexcut checkpoint (the first line is not `FLEXCUT-CHECKPOINT 1`)".into()));
    }
    let (body, sum) = bytes.split_at(bytes.len() - 32);
    if Sha256::digest(body).as_slice() != sum {
        return Err(bad("the checksum does not match: the file is damaged or was cut short".into()));
    }
    let rest = &body[MAGIC.len()..];
    let nl = rest.iter().position(|&b| b == b'\n').ok_or_else(|| bad("no header length line".into()))?;
    let len: usize = std::str::from_utf8(&rest[..nl]).ok().and_then(|s| s.parse().ok()).ok_or_else(|| bad("the header length is not a number".into()))?;
    let rest = &rest[nl + 1..];
    if len > rest.len() {
        return Err(bad(format!("the header claims {len} bytes, {} follow", rest.len())));
    }
    let mut header: Header = serde_json::from_slice(&rest[..len]).map_err(|e| bad(format!("its header does not parse: {e}")))?;
    let mut at = len;
    let mut blobs = Vec::with_capacity(header.histories.len());
    for n in &header.histories {
        blobs.push(match n {
            Some(n) => {
                let end = at.checked_add(*n).filter(|&e| e <= rest.len()).ok_or_else(|| bad("an element history runs past the end of the file".into()))?;
                let b = rest[at..end].to_vec();
                at = end;
                Some(b)
            }
            None => None,
        });
    }
    if at != rest.len() {
        return Err(bad(format!("{} bytes after the last element history", rest.len() - at)));
    }
    header.checkpoint.histories = blobs;
    Ok(header)
}
