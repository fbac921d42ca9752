//! Saving and loading a whole buffer, for exact resume: [`ReplayBuffer::save`] and [`ReplayBuffer::load`].
//!
//! # File format, version 1
//! All integers and floats little-endian.
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic `CAIRNHER` |
//! | 4 | format version `u32` = 1 |
//! | 3 x 8 | shapes: observation, goal, action widths, `u64` each |
//! | 8 | capacity (state rows) `u64` |
//! | 1 | strategy `u8`: 0 future, 1 final, 2 episode, 3 none |
//! | 4 | k `u32` |
//! | 1 | terminal on success `u8` (0 or 1) |
//! | 8 | stored state rows `R`, `u64` |
//! | 8 | stored episodes `u64` |
//! | 8 | stored transitions `u64` |
//! | 8 | next episode id `u64` |
//! | 8 | header checksum: FNV-1a 64 of the 82 bytes above |
//! | `R x W x 4` | the rows' `W = obs + 2 goal + action` floats (`f32`), oldest row first |
//! | `R x 19` | the rows' bookkeeping, oldest first: episode id `u64`, step `u32`, episode length `u32`, subtask `u16`, terminated `u8` |
//! | 8 | checksum: FNV-1a 64 of every byte before it |
//!
//! The header has a checksum of its own so that a damaged size is caught before anything is allocated for it. Only
//! the stored rows are written, oldest first: a loaded buffer holds them from ring row 0 on, which changes nothing
//! that sampling or eviction can see (both work on the rows in insertion order), so the same RNG state gives the
//! same batches after a load as before the save.

use std::fs::{self, File};
use std::io::{self, BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};

use crate::buffer::RowMeta;
use crate::fnv::Fnv1a64;
use crate::{GoalStrategy, HerConfig, HerError, ReplayBuffer, Shapes};

/// The first bytes of every saved buffer.
pub const MAGIC: [u8; 8] = *b"CAIRNHER";
/// The file format version this build writes and reads.
pub const FORMAT_VERSION: u32 = 1;

/// Bytes of the header before its checksum.
const HEADER_BODY: usize = 82;
/// Bytes of the header with its checksum.
const HEADER: usize = HEADER_BODY + 8;
/// Bytes of one row's bookkeeping in the file.
const META_RECORD: usize = 19;
/// Bytes encoded or decoded at a time.
const CHUNK: usize = 1 << 16;
/// Buffer size of the file reader and writer.
const IO_BUFFER: usize = 1 << 20;

impl ReplayBuffer {
    /// Saves the whole buffer (contents, insertion order, episode ids, configuration) to `path`.
    ///
    /// The file is written next to `path` under a temporary name, flushed to disk and renamed over `path`, so `path`
    /// always holds either the old file or the complete new one.
    ///
    /// # Errors
    /// [`HerError::Io`] naming the file when writing or renaming fails; no temporary file is left behind.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), HerError> {
        let path = path.as_ref();
        let temporary = temporary_path(path);
        if let Err(error) = self.write_file(&temporary) {
            // The temporary file may not exist; the write error is the one to report.
            let _ = fs::remove_file(&temporary);
            return Err(error);
        }
        fs::rename(&temporary, path).map_err(|source| {
            let _ = fs::remove_file(&temporary);
            HerError::Io { action: "cannot rename the saved buffer onto", path: path.to_path_buf(), source }
        })
    }

    /// Loads a buffer saved by [`ReplayBuffer::save`], which must hold vectors of `shapes`. Its
    /// [`HerConfig::n_step`], a sampling setting the file does not hold, is 1 (see
    /// [`ReplayBuffer::load_expecting`]), and its discount the default.
    ///
    /// # Errors
    /// [`HerError::ShapeMismatch`] naming both shapes for a buffer of other shapes; [`HerError::NotABufferFile`],
    /// [`HerError::UnsupportedVersion`] or [`HerError::Corrupt`] (checksum mismatch, truncated or overlong file,
    /// inconsistent contents) for a file that cannot be trusted; [`HerError::Io`] when reading fails.
    pub fn load(path: impl AsRef<Path>, shapes: Shapes) -> Result<Self, HerError> {
        Self::load_checked(path.as_ref(), shapes, None)
    }

    /// Loads a buffer saved by [`ReplayBuffer::save`] with `shapes` and configuration `config`: as
    /// [`ReplayBuffer::load`], and a header of another configuration (a damaged or foreign file claiming a huge
    /// capacity, say) is refused before anything is allocated.
    ///
    /// # Errors
    /// As [`ReplayBuffer::load`], and [`HerError::ConfigMismatch`].
    pub fn load_expecting(path: impl AsRef<Path>, shapes: Shapes, config: &HerConfig) -> Result<Self, HerError> {
        Self::load_checked(path.as_ref(), shapes, Some(config))
    }

    fn load_checked(path: &Path, shapes: Shapes, config: Option<&HerConfig>) -> Result<Self, HerError> {
        let corrupt = |reason: String| HerError::Corrupt { path: path.to_path_buf(), reason };
        let read_error = |source| HerError::Io { action: "cannot read", path: path.to_path_buf(), source };
        let file = File::open(path).map_err(read_error)?;
        let file_len = file.metadata().map_err(read_error)?.len();
        let mut reader = HashingReader::new(BufReader::with_capacity(IO_BUFFER, file));

        let mut header = [0u8; HEADER];
        let got = reader.read_up_to(&mut header).map_err(read_error)?;
        if got < MAGIC.len() || header[..MAGIC.len()] != MAGIC {
            return Err(HerError::NotABufferFile { path: path.to_path_buf(), found: header[..got.min(8)].to_vec() });
        }
        let mut fields = FieldReader { bytes: &header[MAGIC.len()..got], at: 0 };
        let version = fields.u32();
        if let Some(found) = version.filter(|&v| v != FORMAT_VERSION) {
            return Err(HerError::UnsupportedVersion { path: path.to_path_buf(), found, supported: FORMAT_VERSION });
        }
        if got < HEADER {
            return Err(corrupt(format!("truncated: the file has {file_len} bytes, the header alone takes {HEADER}")));
        }
        let mut header_hash = Fnv1a64::new();
        header_hash.update(&header[..HEADER_BODY]);
        let stored_header_hash = u64::from_le_bytes(header[HEADER_BODY..HEADER].try_into().unwrap_or_default());
        if header_hash.finish() != stored_header_hash {
            return Err(corrupt(format!(
                "header checksum {stored_header_hash:#018x} does not match its contents ({:#018x})",
                header_hash.finish()
            )));
        }
        let mut header = Header::parse(&mut fields).map_err(corrupt)?;

        if header.shapes != shapes {
            return Err(HerError::ShapeMismatch { path: path.to_path_buf(), expected: shapes, found: header.shapes });
        }
        // `n_step` shapes sampling only and is not stored: the expected configuration's is taken.
        if let Some(expected) = config {
            header.config.n_step = expected.n_step;
            if *expected != header.config {
                return Err(HerError::ConfigMismatch {
                    path: path.to_path_buf(),
                    expected: *expected,
                    found: header.config,
                });
            }
        }
        header.shapes.validate().map_err(|e| corrupt(e.to_string()))?;
        header.config.validate().map_err(|e| corrupt(e.to_string()))?;
        header.check_counts().map_err(corrupt)?;
        let expected_len = header.file_len().ok_or_else(|| corrupt("the header's sizes overflow".into()))?;
        if file_len != expected_len {
            let what = if file_len < expected_len { "truncated" } else { "too long" };
            return Err(corrupt(format!("{what}: the file has {file_len} bytes, its header implies {expected_len}")));
        }

        let mut buffer = ReplayBuffer::new(header.shapes, header.config)?;
        let rows = header.rows;
        let width = header.shapes.row_width();
        let eof_is_truncation = |error: io::Error| {
            if error.kind() == io::ErrorKind::UnexpectedEof {
                corrupt("truncated while reading the rows".into())
            } else {
                read_error(error)
            }
        };
        let mut chunk = vec![0u8; CHUNK];
        for values in buffer.values[..rows * width].chunks_mut(CHUNK / 4) {
            let bytes = &mut chunk[..values.len() * 4];
            reader.read_exact(bytes).map_err(eof_is_truncation)?;
            for (value, raw) in values.iter_mut().zip(bytes.chunks_exact(4)) {
                *value = f32::from_le_bytes([raw[0], raw[1], raw[2], raw[3]]);
            }
        }
        for metas in buffer.meta[..rows].chunks_mut(CHUNK / META_RECORD) {
            let bytes = &mut chunk[..metas.len() * META_RECORD];
            reader.read_exact(bytes).map_err(eof_is_truncation)?;
            for (meta, raw) in metas.iter_mut().zip(bytes.chunks_exact(META_RECORD)) {
                *meta = decode_meta(raw).map_err(corrupt)?;
            }
        }
        let computed = reader.hash.finish();
        let mut stored = [0u8; 8];
        reader.read_exact(&mut stored).map_err(eof_is_truncation)?;
        let stored = u64::from_le_bytes(stored);
        if stored != computed {
            return Err(corrupt(format!("checksum {stored:#018x} does not match the contents ({computed:#018x})")));
        }

        buffer.rows = rows;
        buffer.episodes = header.episodes;
        buffer.transitions = header.transitions;
        buffer.next_episode_id = header.next_episode_id;
        buffer.check_structure().map_err(corrupt)?;
        Ok(buffer)
    }

    fn write_file(&self, path: &Path) -> Result<(), HerError> {
        let write_error = |source| HerError::Io { action: "cannot write", path: path.to_path_buf(), source };
        let file = File::create(path).map_err(write_error)?;
        let mut writer = HashingWriter::new(BufWriter::with_capacity(IO_BUFFER, file));
        self.write_contents(&mut writer).map_err(write_error)?;
        let file = writer.inner.into_inner().map_err(|e| write_error(e.into_error()))?;
        file.sync_all().map_err(write_error)
    }

    fn write_contents(&self, writer: &mut HashingWriter<impl Write>) -> io::Result<()> {
        let mut header = Vec::with_capacity(HEADER);
        header.extend_from_slice(&MAGIC);
        header.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        for n in [self.shapes.observation_dim, self.shapes.goal_dim, self.shapes.action_dim, self.config.capacity] {
            header.extend_from_slice(&(n as u64).to_le_bytes());
        }
        header.push(self.config.strategy.code());
        header.extend_from_slice(&self.config.k.to_le_bytes());
        header.push(u8::from(self.config.terminal_on_success));
        for n in [self.rows, self.episodes, self.transitions] {
            header.extend_from_slice(&(n as u64).to_le_bytes());
        }
        header.extend_from_slice(&self.next_episode_id.to_le_bytes());
        debug_assert_eq!(header.len(), HEADER_BODY);
        let mut header_hash = Fnv1a64::new();
        header_hash.update(&header);
        header.extend_from_slice(&header_hash.finish().to_le_bytes());
        writer.write_all(&header)?;

        let width = self.shapes.row_width();
        let mut chunk = Vec::with_capacity(CHUNK + 4 * width + META_RECORD);
        for offset in 0..self.rows {
            let row = self.row_at(offset);
            for value in &self.values[row * width..(row + 1) * width] {
                chunk.extend_from_slice(&value.to_le_bytes());
            }
            if chunk.len() >= CHUNK {
                writer.write_all(&chunk)?;
                chunk.clear();
            }
        }
        for offset in 0..self.rows {
            encode_meta(&self.meta[self.row_at(offset)], &mut chunk);
            if chunk.len() >= CHUNK {
                writer.write_all(&chunk)?;
                chunk.clear();
            }
        }
        writer.write_all(&chunk)?;
        let checksum = writer.hash.finish();
        writer.write_all(&checksum.to_le_bytes())?;
        writer.inner.flush()
    }

    /// Checks what a loaded buffer's sampling relies on: rows `0 .. rows` hold whole episodes, each a run of states
    /// `0 ..= T` (T >= 1) with one id, the ids consecutive up to `next_episode_id`, counts matching, values finite.
    fn check_structure(&self) -> Result<(), String> {
        let mut offset = 0;
        let mut episodes = 0;
        let mut transitions = 0;
        let mut expected_id = self.next_episode_id.checked_sub(self.episodes as u64).ok_or("episode ids underflow")?;
        while offset < self.rows {
            let first = self.meta[offset];
            let len = first.episode_len as usize;
            if first.step != 0 || len == 0 || offset + len + 1 > self.rows {
                return Err(format!("row {offset} does not start an episode that fits the stored rows"));
            }
            if first.episode_id != expected_id {
                return Err(format!("row {offset} has episode id {}, expected {expected_id}", first.episode_id));
            }
            for step in 0..=len {
                let meta = self.meta[offset + step];
                if meta.step as usize != step
                    || meta.episode_len != first.episode_len
                    || meta.episode_id != first.episode_id
                    || meta.terminated != first.terminated
                {
                    return Err(format!("row {} breaks episode {}", offset + step, first.episode_id));
                }
            }
            offset += len + 1;
            episodes += 1;
            transitions += len;
            expected_id += 1;
        }
        if episodes != self.episodes || transitions != self.transitions || expected_id != self.next_episode_id {
            return Err(format!(
                "rows hold {episodes} episodes and {transitions} transitions, the header says {} and {}",
                self.episodes, self.transitions
            ));
        }
        let width = self.shapes.row_width();
        if let Some(index) = self.values[..self.rows * width].iter().position(|v| !v.is_finite()) {
            return Err(format!("row {} holds the non-finite value {}", index / width, self.values[index]));
        }
        Ok(())
    }
}

/// The header fields after the magic bytes and version.
struct Header {
    shapes: Shapes,
    config: HerConfig,
    rows: usize,
    episodes: usize,
    transitions: usize,
    next_episode_id: u64,
}

impl Header {
    fn parse(fields: &mut FieldReader<'_>) -> Result<Self, String> {
        let short = || "header ends early".to_string();
        let mut size = || fields.u64().ok_or_else(short).and_then(|n| usize::try_from(n).map_err(|_| too_big(n)));
        let shapes = Shapes::new(size()?, size()?, size()?);
        let capacity = size()?;
        let strategy_code = fields.u8().ok_or_else(short)?;
        let strategy =
            GoalStrategy::from_code(strategy_code).ok_or(format!("unknown strategy code {strategy_code}"))?;
        let k = fields.u32().ok_or_else(short)?;
        let terminal_on_success = match fields.u8().ok_or_else(short)? {
            0 => false,
            1 => true,
            other => return Err(format!("terminal_on_success byte is {other}, expected 0 or 1")),
        };
        let mut size = || fields.u64().ok_or_else(short).and_then(|n| usize::try_from(n).map_err(|_| too_big(n)));
        let (rows, episodes, transitions) = (size()?, size()?, size()?);
        let next_episode_id = fields.u64().ok_or_else(short)?;
        Ok(Self {
            shapes,
            config: HerConfig { capacity, strategy, k, terminal_on_success, n_step: 1 },
            rows,
            episodes,
            transitions,
            next_episode_id,
        })
    }

    fn check_counts(&self) -> Result<(), String> {
        if self.rows > self.config.capacity
            || self.episodes.checked_add(self.transitions) != Some(self.rows)
            || self.episodes as u64 > self.next_episode_id
        {
            return Err(format!(
                "header counts are inconsistent: {} rows, {} episodes, {} transitions, capacity {}, next id {}",
                self.rows, self.episodes, self.transitions, self.config.capacity, self.next_episode_id
            ));
        }
        Ok(())
    }

    /// The length in bytes of a file with this header.
    fn file_len(&self) -> Option<u64> {
        let row = self.shapes.row_width().checked_mul(4)?.checked_add(META_RECORD)?;
        let body = self.rows.checked_mul(row)?;
        u64::try_from(body).ok()?.checked_add((HEADER + 8) as u64)
    }
}

fn too_big(n: u64) -> String {
    format!("header size {n} does not fit this machine")
}

/// Reads little-endian fields from a byte slice.
struct FieldReader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl FieldReader<'_> {
    fn take<const N: usize>(&mut self) -> Option<[u8; N]> {
        let bytes = self.bytes.get(self.at..self.at + N)?;
        self.at += N;
        bytes.try_into().ok()
    }

    fn u8(&mut self) -> Option<u8> {
        self.take::<1>().map(|[b]| b)
    }

    fn u32(&mut self) -> Option<u32> {
        self.take().map(u32::from_le_bytes)
    }

    fn u64(&mut self) -> Option<u64> {
        self.take().map(u64::from_le_bytes)
    }
}

fn encode_meta(meta: &RowMeta, out: &mut Vec<u8>) {
    out.extend_from_slice(&meta.episode_id.to_le_bytes());
    out.extend_from_slice(&meta.step.to_le_bytes());
    out.extend_from_slice(&meta.episode_len.to_le_bytes());
    out.extend_from_slice(&meta.subtask.to_le_bytes());
    out.push(u8::from(meta.terminated));
}

fn decode_meta(raw: &[u8]) -> Result<RowMeta, String> {
    let mut fields = FieldReader { bytes: raw, at: 0 };
    let short = || "row record ends early".to_string();
    let episode_id = fields.u64().ok_or_else(short)?;
    let step = fields.u32().ok_or_else(short)?;
    let episode_len = fields.u32().ok_or_else(short)?;
    let subtask = fields.take::<2>().map(u16::from_le_bytes).ok_or_else(short)?;
    let terminated = match fields.u8().ok_or_else(short)? {
        0 => false,
        1 => true,
        other => return Err(format!("a row's terminated byte is {other}, expected 0 or 1")),
    };
    Ok(RowMeta { episode_id, step, episode_len, subtask, terminated })
}

/// `path` with `.tmp-<process id>` appended, in the same directory so that the rename stays on one file system.
fn temporary_path(path: &Path) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(format!(".tmp-{}", std::process::id()));
    PathBuf::from(name)
}

/// A writer that hashes everything written through it.
struct HashingWriter<W> {
    inner: W,
    hash: Fnv1a64,
}

impl<W: Write> HashingWriter<W> {
    fn new(inner: W) -> Self {
        Self { inner, hash: Fnv1a64::new() }
    }

    fn write_all(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.hash.update(bytes);
        self.inner.write_all(bytes)
    }
}

/// A reader that hashes everything read through it.
struct HashingReader<R> {
    inner: R,
    hash: Fnv1a64,
}

impl<R: Read> HashingReader<R> {
    fn new(inner: R) -> Self {
        Self { inner, hash: Fnv1a64::new() }
    }

    fn read_exact(&mut self, buf: &mut [u8]) -> io::Result<()> {
        self.inner.read_exact(buf)?;
        self.hash.update(buf);
        Ok(())
    }

    /// Reads until `buf` is full or the input ends; returns the bytes read.
    fn read_up_to(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let mut filled = 0;
        while filled < buf.len() {
            match self.inner.read(&mut buf[filled..]) {
                Ok(0) => break,
                Ok(n) => filled += n,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => return Err(e),
            }
        }
        self.hash.update(&buf[..filled]);
        Ok(filled)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn meta_records_round_trip() {
        let meta = RowMeta { episode_id: 1 << 40, step: 7, episode_len: 9, subtask: 513, terminated: true };
        let mut bytes = Vec::new();
        encode_meta(&meta, &mut bytes);
        assert_eq!(bytes.len(), META_RECORD);
        assert_eq!(decode_meta(&bytes).unwrap(), meta);
        bytes[18] = 2;
        assert!(decode_meta(&bytes).unwrap_err().contains("terminated byte is 2"));
    }

    #[test]
    fn temporary_file_sits_beside_the_target() {
        let t = temporary_path(Path::new("/runs/a/replay.bin"));
        assert_eq!(t.parent(), Some(Path::new("/runs/a")));
        assert!(t.to_string_lossy().starts_with("/runs/a/replay.bin.tmp-"));
    }
}
