//! Checkpoint files of long runs (`comminute liggghts run`, `comminute mill`): the complete
//! state of a run, written atomically (temporary file + rename) so that a run stopped at any
//! moment continues from the last checkpoint with `--resume` and ends bit for bit as an
//! uninterrupted run would.
//!
//! Layout (all integers little-endian):
//!
//! ```text
//! magic "comminute-ckpt\0\0" (16 bytes)
//! u64 header length, header (postcard of [`Header`])
//! u64 state length, state (postcard of the run's state structs, serde derives)
//! sha256 of everything above (32 bytes)
//! ```
//!
//! The state is encoded with postcard (serde), f64 as their IEEE bits, so a state read back is
//! the state written to the last bit. The header names the kind of run, the program version and
//! checkpoint format, and a sha256 of the run's input (script or scene text and the options
//! that change the run); [`read`] refuses a file whose checksum fails (truncated, corrupted), of
//! another kind, program or format, or written for another input, with an input error (exit
//! status 2) that names the file and what differs.

use super::write_atomic;
use crate::error::{Error, Result};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// File name of the checkpoint inside a run's output folder.
pub const FILE_NAME: &str = "checkpoint.bin";

/// Version of the checkpoint layout and of the state structs it holds.
pub const FORMAT: u32 = 3;

const MAGIC: &[u8; 16] = b"comminute-ckpt\0\0";

/// What a checkpoint says about itself (read before the state, for the checks and messages).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// Kind of run: `"liggghts run"`, `"mill"`.
    pub kind: String,
    /// Program and checkpoint format that wrote it ([`program_id`]).
    pub program: String,
    /// sha256 (hex) of the input: see [`input_sha256`].
    pub input_sha256: String,
    /// The input file as given on the command line (for messages).
    pub input: String,
    /// Where the run stood, in words (for messages).
    pub position: String,
    /// Steps done when it was written.
    pub step: u64,
}

/// The program version and checkpoint format, as stored in and compared with a checkpoint.
pub fn program_id() -> String {
    format!(
        "comminute {} (checkpoint format {FORMAT})",
        env!("CARGO_PKG_VERSION")
    )
}

/// sha256 (hex) of the parts of a run's input (script or scene text, option values), each
/// length-prefixed so that different splits give different hashes.
pub fn input_sha256(parts: &[&[u8]]) -> String {
    let mut h = Sha256::new();
    for p in parts {
        h.update((p.len() as u64).to_le_bytes());
        h.update(p);
    }
    hex(&h.finalize())
}

/// sha256 (hex) of one file's bytes.
pub fn sha256_hex(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

fn hex(b: &[u8]) -> String {
    b.iter().map(|x| format!("{x:02x}")).collect()
}

/// What was checkpointed in a run (`liggghts run`, `mill`), for its summary.
#[derive(Debug, Clone, Default, Serialize)]
pub struct CheckpointReport {
    /// The checkpoint file.
    pub path: PathBuf,
    /// Checkpoints written by this run.
    pub written: u64,
    /// Step of the last one written (the script's LIGGGHTS step for `liggghts run`), with its
    /// size and write time.
    pub last: Option<(u64, Written)>,
    /// Step the run resumed from.
    pub resumed_from_step: Option<u64>,
    /// True when the run stopped at its `--max-steps` with only a checkpoint (`mill`; its
    /// outputs are not written).
    pub stopped: bool,
}

/// Size and duration of one checkpoint write.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Written {
    /// File size (bytes).
    pub bytes: u64,
    /// Wall-clock seconds to encode and write it.
    pub seconds: f64,
}

/// Writes `state` with `header` to `path` atomically (a half-written checkpoint never replaces
/// the previous one). Creates the parent folder if needed.
pub fn write<T: Serialize + ?Sized>(path: &Path, header: &Header, state: &T) -> Result<Written> {
    let t0 = Instant::now();
    let enc = |what: &str, e: postcard::Error| {
        Error::Internal(format!(
            "checkpoint {}: encoding the {what}: {e}",
            path.display()
        ))
    };
    let head = postcard::to_stdvec(header).map_err(|e| enc("header", e))?;
    let body = postcard::to_stdvec(state).map_err(|e| enc("state", e))?;
    let mut buf = Vec::with_capacity(16 + 8 + head.len() + 8 + body.len() + 32);
    buf.extend_from_slice(MAGIC);
    buf.extend_from_slice(&(head.len() as u64).to_le_bytes());
    buf.extend_from_slice(&head);
    buf.extend_from_slice(&(body.len() as u64).to_le_bytes());
    buf.extend_from_slice(&body);
    let digest = Sha256::digest(&buf);
    buf.extend_from_slice(&digest);
    if let Some(parent) = path.parent() {
        if !parent.as_os_str().is_empty() {
            std::fs::create_dir_all(parent).map_err(|e| Error::io(parent, e))?;
        }
    }
    write_atomic(path, &buf)?;
    Ok(Written {
        bytes: buf.len() as u64,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

/// Reads the header of the checkpoint at `path` after checking its checksum, and returns it
/// with the encoded state.
fn open(path: &Path) -> Result<(Header, Vec<u8>)> {
    let bytes = std::fs::read(path).map_err(|e| {
        Error::input(format!(
            "--resume: checkpoint {}: {e} (nothing to resume: run without --resume)",
            path.display()
        ))
    })?;
    let bad = |what: &str| {
        Error::input(format!(
            "--resume: checkpoint {}: {what}; remove it and run without --resume",
            path.display()
        ))
    };
    if bytes.len() < 16 || &bytes[..16] != MAGIC {
        return Err(bad("not a comminute checkpoint"));
    }
    if bytes.len() < 16 + 8 + 8 + 32 {
        return Err(bad(&format!("truncated ({} bytes)", bytes.len())));
    }
    let (data, digest) = bytes.split_at(bytes.len() - 32);
    if Sha256::digest(data).as_slice() != digest {
        return Err(bad(&format!(
            "truncated or corrupted ({} bytes, checksum mismatch)",
            bytes.len()
        )));
    }
    let len_at = |at: usize| -> Result<usize> {
        let b: [u8; 8] = data
            .get(at..at + 8)
            .and_then(|s| s.try_into().ok())
            .ok_or_else(|| bad("truncated"))?;
        Ok(u64::from_le_bytes(b) as usize)
    };
    let hl = len_at(16)?;
    let head = data
        .get(24..24usize.saturating_add(hl))
        .ok_or_else(|| bad("truncated header"))?;
    let bl = len_at(24 + hl)?;
    let body = data
        .get(32 + hl..(32 + hl).saturating_add(bl))
        .ok_or_else(|| bad("truncated state"))?;
    if 32 + hl + bl != data.len() {
        return Err(bad("trailing bytes after the state"));
    }
    let header: Header =
        postcard::from_bytes(head).map_err(|e| bad(&format!("unreadable header ({e})")))?;
    Ok((header, body.to_vec()))
}

/// Reads the checkpoint at `path` of a run of `kind` with input hash `input_sha256` (from
/// [`input_sha256`]); refuses (input error naming the file and what differs) a truncated or
/// corrupted file, one of another kind, program version or format, or of another input.
pub fn read<T: DeserializeOwned>(
    path: &Path,
    kind: &str,
    input: &str,
    input_sha256: &str,
) -> Result<(Header, T)> {
    let (h, body) = open(path)?;
    let refuse = |what: String| {
        Error::input(format!(
            "--resume: checkpoint {} {what}; remove it and run without --resume",
            path.display()
        ))
    };
    if h.kind != kind {
        return Err(refuse(format!(
            "is of a '{}' run, not of a '{kind}' run",
            h.kind
        )));
    }
    if h.program != program_id() {
        return Err(refuse(format!(
            "was written by {}, this is {}",
            h.program,
            program_id()
        )));
    }
    if h.input_sha256 != input_sha256 {
        return Err(refuse(format!(
            "was written for another input: {} (sha256 {}), not {input} (sha256 {input_sha256}) \
             as given now (text or run options differ)",
            h.input, h.input_sha256
        )));
    }
    let state = postcard::from_bytes(&body).map_err(|e| {
        Error::input(format!(
            "--resume: checkpoint {}: the state does not decode ({e}); remove it and run \
             without --resume",
            path.display()
        ))
    })?;
    Ok((h, state))
}

/// When a run writes its checkpoint: every `every` of wall-clock time, checked by the time loop
/// every so many steps.
#[derive(Debug, Clone)]
pub struct Schedule {
    /// The checkpoint file.
    pub path: PathBuf,
    every: Option<Duration>,
    last: Instant,
}

impl Schedule {
    /// A schedule writing `path` every `every_s` wall-clock seconds (0 = only when the run
    /// stops early). Errors on a negative or non-finite interval (naming the flag).
    pub fn new(path: PathBuf, every_s: f64) -> Result<Self> {
        if !(every_s >= 0.0 && every_s.is_finite()) {
            return Err(Error::input(format!(
                "--checkpoint-every {every_s}: must be a non-negative number of seconds"
            )));
        }
        Ok(Self {
            path,
            every: (every_s > 0.0).then(|| Duration::from_secs_f64(every_s)),
            last: Instant::now(),
        })
    }

    /// True when the interval has passed since the last write (or the start).
    #[inline]
    pub fn due(&self) -> bool {
        self.every.is_some_and(|e| self.last.elapsed() >= e)
    }

    /// Restarts the interval (after a write).
    pub fn written(&mut self) {
        self.last = Instant::now();
    }
}

/// Set by SIGINT or SIGTERM once [`catch_stop_signals`] is on.
static STOP: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

#[cfg(unix)]
extern "C" fn on_stop_signal(sig: libc::c_int) {
    // Async-signal-safe only: an atomic store; a second signal ends the process the default way.
    if STOP.swap(true, std::sync::atomic::Ordering::SeqCst) {
        // SAFETY: signal and raise are async-signal-safe.
        unsafe {
            libc::signal(sig, libc::SIG_DFL);
            libc::raise(sig);
        }
    }
}

/// Makes SIGINT (Ctrl-C) and SIGTERM ask a checkpointed run to stop: the time loop writes a
/// checkpoint at its next check and ends with an error that says how to resume. A second
/// signal ends the process at once. A no-op off Unix.
pub fn catch_stop_signals() {
    #[cfg(unix)]
    // SAFETY: installs a handler that only stores to an atomic (see `on_stop_signal`).
    unsafe {
        let h = on_stop_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
        libc::signal(libc::SIGINT, h);
        libc::signal(libc::SIGTERM, h);
    }
}

/// True once a stop signal arrived (see [`catch_stop_signals`]).
#[inline]
pub fn stop_requested() -> bool {
    STOP.load(std::sync::atomic::Ordering::Relaxed)
}

/// The error a run stopped by a signal ends with (exit status 2, as the user's doing), naming
/// the checkpoint to resume from.
pub fn stopped_error(path: &Path, position: &str) -> Error {
    Error::input(format!(
        "stopped by a signal at {position}: checkpoint {} written; continue with --resume",
        path.display()
    ))
}

/// One line for the progress output about a checkpoint written.
pub fn describe(path: &Path, w: &Written, position: &str) -> String {
    format!(
        "checkpoint {} written at {position} ({:.3} MB in {:.3} s)",
        path.display(),
        w.bytes as f64 / 1e6,
        w.seconds
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header(input: &str) -> Header {
        Header {
            kind: "test".into(),
            program: program_id(),
            input_sha256: input_sha256(&[input.as_bytes()]),
            input: input.into(),
            position: "step 3".into(),
            step: 3,
        }
    }

    /// A state read back is the state written, to the last bit (NaN payloads and signed zeros
    /// included); a truncated, corrupted or foreign file is refused naming the file.
    #[test]
    fn round_trip_and_refusals() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("sub").join(FILE_NAME);
        let state: (Vec<f64>, u64, String) = (
            vec![0.1, -0.0, f64::from_bits(0x7ff8_0000_0000_1234), 1e-300],
            7,
            "x".into(),
        );
        let h = header("a");
        let w = write(&p, &h, &state).unwrap();
        assert_eq!(w.bytes, std::fs::metadata(&p).unwrap().len());
        let (h2, back): (Header, (Vec<f64>, u64, String)) =
            read(&p, "test", "a", &h.input_sha256).unwrap();
        assert_eq!(h2, h);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&back.0), bits(&state.0));
        assert_eq!((back.1, &back.2), (state.1, &state.2));
        // Another input, another kind.
        let e =
            read::<(Vec<f64>, u64, String)>(&p, "test", "b", &input_sha256(&[b"b"])).unwrap_err();
        assert!(e.to_string().contains("another input"), "{e}");
        assert_eq!(e.exit_code(), 2);
        let e = read::<(Vec<f64>, u64, String)>(&p, "mill", "a", &h.input_sha256).unwrap_err();
        assert!(e.to_string().contains("not of a 'mill' run"), "{e}");
        // Truncated and flipped.
        let bytes = std::fs::read(&p).unwrap();
        std::fs::write(&p, &bytes[..bytes.len() - 5]).unwrap();
        let e = read::<(Vec<f64>, u64, String)>(&p, "test", "a", &h.input_sha256).unwrap_err();
        assert!(e.to_string().contains("truncated or corrupted"), "{e}");
        assert!(e.to_string().contains(FILE_NAME), "{e}");
        let mut flipped = bytes.clone();
        flipped[40] ^= 1;
        std::fs::write(&p, &flipped).unwrap();
        let e = read::<(Vec<f64>, u64, String)>(&p, "test", "a", &h.input_sha256).unwrap_err();
        assert!(e.to_string().contains("checksum mismatch"), "{e}");
        std::fs::write(&p, b"hello").unwrap();
        let e = read::<(Vec<f64>, u64, String)>(&p, "test", "a", &h.input_sha256).unwrap_err();
        assert!(e.to_string().contains("not a comminute checkpoint"), "{e}");
    }
}
