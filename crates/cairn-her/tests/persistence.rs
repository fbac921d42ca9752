//! Saving and loading: an exact round trip (same batches from the same RNG state, before and after more pushes), and
//! every damaged, truncated or foreign file is an error.

mod common;

use std::fs;

use cairn_her::{FORMAT_VERSION, GoalStrategy, HerConfig, HerError, MAGIC, ReplayBuffer, Shapes};
use common::{MARKED, Modelled, marked_episode, marked_reward};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// A buffer that has wrapped around: its oldest row is not ring row 0.
fn wrapped_buffer() -> ReplayBuffer {
    let config = HerConfig { capacity: 40, strategy: GoalStrategy::Future, k: 3, terminal_on_success: true, n_step: 1 };
    let mut model = Modelled::new(MARKED, config);
    for n in 0..13 {
        model.push(marked_episode(1 + (n * 7) % 11, n as u64, n % 4 == 0, n as u64));
    }
    assert!(model.buffer.episode_ids().start > 0, "the buffer evicted episodes");
    model.buffer
}

fn saved(buffer: &ReplayBuffer) -> (tempfile::TempDir, std::path::PathBuf, Vec<u8>) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("replay.bin");
    buffer.save(&path).unwrap();
    let bytes = fs::read(&path).unwrap();
    (dir, path, bytes)
}

#[test]
fn round_trip_gives_identical_batches() {
    let mut original = wrapped_buffer();
    let (_dir, path, bytes) = saved(&original);
    assert_eq!(&bytes[..8], &MAGIC);
    assert_eq!(u32::from_le_bytes(bytes[8..12].try_into().unwrap()), FORMAT_VERSION);
    assert_eq!(bytes.len(), 90 + original.rows_used() * (MARKED.row_width() * 4 + 19) + 8);

    let mut loaded = ReplayBuffer::load(&path, MARKED).unwrap();
    assert_eq!(loaded, original);
    assert_eq!(loaded.config(), original.config());
    assert_eq!(loaded.episode_ids(), original.episode_ids());
    let reward = marked_reward();
    let (mut rng_a, mut rng_b) = (ChaCha8Rng::seed_from_u64(9), ChaCha8Rng::seed_from_u64(9));
    for _ in 0..5 {
        let a = original.sample(128, &mut rng_a, &reward).unwrap();
        let b = loaded.sample(128, &mut rng_b, &reward).unwrap();
        assert_eq!(a, b);
    }
    // Pushing on after the load evicts the same episodes and keeps the batches equal.
    for n in 0..6 {
        let episode = marked_episode(3 + n, 100 + n as u64, false, n as u64);
        assert_eq!(original.push(&episode).unwrap(), loaded.push(&episode).unwrap());
        assert_eq!(original.episode_ids(), loaded.episode_ids());
        assert_eq!(original.sample(64, &mut rng_a, &reward).unwrap(), loaded.sample(64, &mut rng_b, &reward).unwrap());
    }
    assert_eq!(loaded, original);
}

#[test]
fn empty_buffer_round_trips() {
    let buffer = ReplayBuffer::new(MARKED, HerConfig { capacity: 16, ..HerConfig::default() }).unwrap();
    let (_dir, path, _) = saved(&buffer);
    let loaded = ReplayBuffer::load(&path, MARKED).unwrap();
    assert_eq!(loaded, buffer);
    assert!(loaded.is_empty());
}

#[test]
fn every_flipped_byte_is_an_error() {
    let buffer = wrapped_buffer();
    let (dir, _, bytes) = saved(&buffer);
    let damaged = dir.path().join("damaged.bin");
    for at in 0..bytes.len() {
        let mut copy = bytes.clone();
        copy[at] ^= 0x10;
        fs::write(&damaged, &copy).unwrap();
        assert!(ReplayBuffer::load(&damaged, MARKED).is_err(), "flipping byte {at} of {} went unnoticed", bytes.len());
    }
}

#[test]
fn every_truncation_is_an_error() {
    let buffer = wrapped_buffer();
    let (dir, _, bytes) = saved(&buffer);
    let short = dir.path().join("short.bin");
    for len in 0..bytes.len() {
        fs::write(&short, &bytes[..len]).unwrap();
        let err = ReplayBuffer::load(&short, MARKED).unwrap_err();
        let expected = if len < 8 {
            matches!(err, HerError::NotABufferFile { .. })
        } else {
            matches!(&err, HerError::Corrupt { reason, .. } if reason.contains("truncated"))
        };
        assert!(expected, "truncated to {len}: {err}");
    }
    let mut long = bytes.clone();
    long.push(0);
    fs::write(&short, &long).unwrap();
    let err = ReplayBuffer::load(&short, MARKED).unwrap_err().to_string();
    assert!(err.contains("too long"), "{err}");
}

#[test]
fn checksum_mismatch_names_the_file() {
    let (dir, _, mut bytes) = saved(&wrapped_buffer());
    let at = bytes.len() / 2;
    bytes[at] = bytes[at].wrapping_add(1);
    let path = dir.path().join("bad.bin");
    fs::write(&path, &bytes).unwrap();
    let err = ReplayBuffer::load(&path, MARKED).unwrap_err().to_string();
    assert!(err.contains("bad.bin") && err.contains("checksum"), "{err}");
}

#[test]
fn another_shape_is_refused_naming_both() {
    let (_dir, path, _) = saved(&wrapped_buffer());
    let err = ReplayBuffer::load(&path, Shapes::new(44, 7, 3)).unwrap_err();
    assert!(matches!(err, HerError::ShapeMismatch { .. }));
    let message = err.to_string();
    assert!(message.contains("observation 3, goal 2, action 2"), "{message}");
    assert!(message.contains("observation 44, goal 7, action 3"), "{message}");
}

#[test]
fn foreign_and_missing_files_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let text = dir.path().join("notes.txt");
    fs::write(&text, "a text file, long enough to fill a header and more ............................").unwrap();
    assert!(matches!(ReplayBuffer::load(&text, MARKED), Err(HerError::NotABufferFile { .. })));
    let missing = dir.path().join("missing.bin");
    let err = ReplayBuffer::load(&missing, MARKED).unwrap_err();
    assert!(matches!(err, HerError::Io { .. }) && err.to_string().contains("missing.bin"), "{err}");

    let (_d, path, mut bytes) = saved(&wrapped_buffer());
    bytes[8..12].copy_from_slice(&7u32.to_le_bytes());
    fs::write(&path, &bytes).unwrap();
    let err = ReplayBuffer::load(&path, MARKED).unwrap_err().to_string();
    assert!(err.contains("version 7"), "{err}");
}

#[test]
fn saving_replaces_atomically_and_leaves_no_temporary_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("replay.bin");
    let mut buffer = wrapped_buffer();
    buffer.save(&path).unwrap();
    buffer.push(&marked_episode(5, 999, false, 1)).unwrap();
    buffer.save(&path).unwrap();
    assert_eq!(ReplayBuffer::load(&path, MARKED).unwrap(), buffer);
    let names: Vec<_> = fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names, vec![std::ffi::OsString::from("replay.bin")]);
    // A save into a missing directory is an error naming the path.
    let err = buffer.save(dir.path().join("no/such/dir/replay.bin")).unwrap_err().to_string();
    assert!(err.contains("no/such/dir"), "{err}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// Random buffers round trip exactly, and a random damaged byte is caught.
    #[test]
    fn random_buffers_round_trip(
        capacity in 4usize..60,
        lengths in proptest::collection::vec(1usize..10, 0..20),
        at in any::<prop::sample::Index>(),
        flip in 1u8..=255,
    ) {
        let mut model = Modelled::new(MARKED, HerConfig { capacity, ..HerConfig::default() });
        for (n, &len) in lengths.iter().enumerate().filter(|(_, l)| **l < capacity) {
            model.push(marked_episode(len, n as u64, n % 2 == 1, n as u64));
        }
        let (dir, path, mut bytes) = saved(&model.buffer);
        let loaded = ReplayBuffer::load(&path, MARKED).unwrap();
        prop_assert_eq!(&loaded, &model.buffer);
        if !loaded.is_empty() {
            let reward = marked_reward();
            let a = loaded.sample(32, &mut ChaCha8Rng::seed_from_u64(1), &reward).unwrap();
            let b = model.buffer.sample(32, &mut ChaCha8Rng::seed_from_u64(1), &reward).unwrap();
            prop_assert_eq!(a, b);
        }
        let at = at.index(bytes.len());
        bytes[at] ^= flip;
        let damaged = dir.path().join("damaged.bin");
        fs::write(&damaged, &bytes).unwrap();
        prop_assert!(ReplayBuffer::load(&damaged, MARKED).is_err(), "damaged byte {} went unnoticed", at);
    }
}

#[test]
fn a_file_of_another_configuration_is_refused_before_it_is_allocated() {
    let buffer = wrapped_buffer();
    let (_dir, path, _) = saved(&buffer);
    assert_eq!(ReplayBuffer::load_expecting(&path, MARKED, buffer.config()).unwrap(), buffer);
    // What a configuration asks for is what gets allocated: a header claiming more is not trusted.
    let other = HerConfig { capacity: 1 << 40, ..*buffer.config() };
    let err = ReplayBuffer::load_expecting(&path, MARKED, &other).unwrap_err();
    assert!(matches!(err, HerError::ConfigMismatch { .. }), "{err}");
    assert!(err.to_string().contains("replay.bin") && err.to_string().contains("1099511627776"), "{err}");
}

#[test]
fn the_n_step_setting_is_the_loader_s_not_the_file_s() {
    let buffer = wrapped_buffer();
    let (_dir, path, _) = saved(&buffer);
    let three = HerConfig { n_step: 3, ..*buffer.config() };
    let loaded = ReplayBuffer::load_expecting(&path, MARKED, &three).unwrap();
    assert_eq!(loaded.config(), &three);
    assert_eq!(ReplayBuffer::load(&path, MARKED).unwrap().config().n_step, 1);
}
