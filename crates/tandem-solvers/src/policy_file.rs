//! Policy files: a solved policy in bincode 2 (serde mode) behind a checked header, refused
//! with a distinct message when it is not a policy file, truncated, damaged, of a newer
//! format version, or solved for another model.
//!
//! Layout of format version 2 (integers little-endian; version 1 had the same header, a
//! payload without the solver specification, and another checksum; it is refused with a
//! message naming both versions):
//!
//! | bytes   | what |
//! |---------|------|
//! | 0..13   | the magic `TANDEMPOLICY\0` |
//! | 13..17  | the format version, u32 |
//! | 17..21  | its bitwise complement, so that a damaged version field is told from a newer version |
//! | 21..29  | the payload length, u64 |
//! | 29..37  | the payload checksum, u64 |
//! | 37..45  | the header checksum of bytes 0..37, u64 |
//! | 45..    | the payload: bincode of [`PolicyFile`] (solver, its specification, model fingerprint, policy) |
//!
//! The first 21 bytes are the same in every format version, so that a newer file is always
//! recognised as such. The checksum ([`checksum`], tandem-pomdp's
//! [`Checksum64`], the hash of model fingerprints too) changes
//! whenever any single 8-byte word of its input changes, so every single flipped byte is
//! detected.
//!
//! Libraries never touch the file system: writing a file atomically (to a temporary file in
//! the same directory, then renamed over the target) is the command-line tool's job; this
//! module only turns a [`PolicyFile`] into bytes ([`encode`], [`write_to`]) and back
//! ([`decode`]).

use std::io::{self, Write};
use std::sync::Arc;

use serde::{Deserialize, Serialize};
use tandem_pomdp::hash::Checksum64;
use tandem_pomdp::{AlphaVectorPolicy, AlphaVectors, Momdp, OnlineModel};

use crate::catalog::{Solved, SolvedPolicy, SolverSpec};
use crate::core::budget::Budget;
use crate::grid::belief_mdp::{BeliefGridPolicy, BeliefGridValues};
use crate::grid::freudenthal::grid_vertices;
use crate::mdp::mmdp::JointActionPolicy;
use crate::mdp::value_iteration::MdpPolicy;
use crate::online::belief_tree::{OnlineConfig, OnlinePolicy};
use crate::online::explicit::ExplicitModel;
use crate::online::pomcp::{PomcpConfig, PomcpPolicy};

/// The first bytes of every tandem policy file.
pub const MAGIC: &[u8; 13] = b"TANDEMPOLICY\0";

/// The format version this crate writes, and the newest it reads.
pub const FORMAT_VERSION: u32 = 2;

/// The largest payload [`decode`] accepts, in bytes (1 GiB); bincode decodes under the same
/// limit, so a file can never make the decoder allocate more.
pub const DECODE_LIMIT: usize = 1 << 30;

/// Bytes common to every format version: the magic, the version and its complement.
const PRELUDE_LEN: usize = 21;

/// The whole header of format versions 1 and 2.
const HEADER_LEN: usize = 45;

/// A policy with what it was solved by and for.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PolicyFile {
    /// The solver's name.
    pub solver: String,
    /// What was solved: the solver, its settings and its target.
    pub spec: SolverSpec,
    /// The fingerprint of the model the policy acts on: [`Momdp::fingerprint`], or for an
    /// online planner solved on a model given by its belief-space step,
    /// [`OnlineModel::fingerprint`].
    pub fingerprint: u64,
    /// The policy.
    pub payload: PolicyPayload,
}

impl PolicyFile {
    /// The file of a policy solved with `spec` for `model` (the model the policy acts on: for
    /// an MMDP policy, the MOMDP, not the joint model).
    pub fn new(spec: &SolverSpec, model: &Momdp, payload: PolicyPayload) -> Self {
        PolicyFile {
            solver: spec.name().to_string(),
            spec: spec.clone(),
            fingerprint: model.fingerprint(),
            payload,
        }
    }

    /// The file of a solve's policy, for the model it was solved for.
    pub fn of_solved(solved: &Solved, model: &Momdp) -> Self {
        PolicyFile::new(&solved.spec, model, PolicyPayload::from(&solved.policy))
    }

    /// The file of an online planner's policy (from [`crate::solve_online`]) for the online
    /// model it plans on.
    pub fn of_online(solved: &Solved, model: &dyn OnlineModel) -> Self {
        PolicyFile {
            solver: solved.spec.name().to_string(),
            spec: solved.spec.clone(),
            fingerprint: model.fingerprint(),
            payload: PolicyPayload::from(&solved.policy),
        }
    }

    /// Whether the policy plans online (its payload holds settings, and it acts on any
    /// online model with its fingerprint).
    pub fn plans_online(&self) -> bool {
        matches!(
            self.payload,
            PolicyPayload::Pomcp(_) | PolicyPayload::Online(_)
        )
    }

    /// The policy of an online planner, ready to plan on `model` (a model given by its
    /// belief-space step, which must be the one the file was solved for). Refuses, naming
    /// the enumerated model, a policy that is not an online planner's.
    pub fn into_online_policy(
        self,
        model: Arc<dyn OnlineModel>,
    ) -> Result<SolvedPolicy, PolicyFileError> {
        let fingerprint = model.fingerprint();
        if self.fingerprint != fingerprint {
            return Err(PolicyFileError::OtherModel {
                file: self.fingerprint,
                model: fingerprint,
            });
        }
        let misfit = |e: crate::SolverError| PolicyFileError::DoesNotFit {
            what: e.to_string(),
        };
        match self.payload {
            PolicyPayload::Pomcp(config) => Ok(SolvedPolicy::Pomcp(
                PomcpPolicy::on(model, config).map_err(misfit)?,
            )),
            PolicyPayload::Online(config) => Ok(SolvedPolicy::Online(
                OnlinePolicy::new(model, config).map_err(misfit)?,
            )),
            other => Err(PolicyFileError::DoesNotFit {
                what: format!(
                    "it holds {}, which act on the enumerated model only",
                    other.kind()
                ),
            }),
        }
    }

    /// The policy, ready to act on `model` (which must be the model it was decoded for).
    pub fn into_policy(self, model: &Arc<Momdp>) -> Result<SolvedPolicy, PolicyFileError> {
        check_model(&self, model)?;
        Ok(match self.payload {
            PolicyPayload::AlphaVectors(table) => SolvedPolicy::AlphaVectors(
                table
                    .to_policy(model)
                    .map_err(|what| PolicyFileError::DoesNotFit { what })?,
            ),
            PolicyPayload::JointAction(p) => SolvedPolicy::JointAction(p),
            PolicyPayload::BeliefGrid(values) => SolvedPolicy::BeliefGrid(
                BeliefGridPolicy::from_values(Arc::clone(model), values).map_err(|e| {
                    PolicyFileError::DoesNotFit {
                        what: e.to_string(),
                    }
                })?,
            ),
            PolicyPayload::Mdp(p) => SolvedPolicy::Mdp(p),
            PolicyPayload::Pomcp(config) => {
                SolvedPolicy::Pomcp(PomcpPolicy::new(Arc::clone(model), config).map_err(|e| {
                    PolicyFileError::DoesNotFit {
                        what: e.to_string(),
                    }
                })?)
            }
            PolicyPayload::Online(config) => {
                let misfit = |e: crate::SolverError| PolicyFileError::DoesNotFit {
                    what: e.to_string(),
                };
                let explicit =
                    ExplicitModel::new(Arc::clone(model), &Budget::unlimited()).map_err(misfit)?;
                SolvedPolicy::Online(OnlinePolicy::new(Arc::new(explicit), config).map_err(misfit)?)
            }
        })
    }
}

/// The policy stored in a file, one variant per kind of policy.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub enum PolicyPayload {
    /// Alpha vectors per observed part (QMDP, and any alpha-vector solver).
    AlphaVectors(AlphaVectorTable),
    /// The MMDP's joint action per observed part.
    JointAction(JointActionPolicy),
    /// The belief-MDP's resolution and vertex values.
    BeliefGrid(BeliefGridValues),
    /// MDP value iteration's greedy table.
    Mdp(MdpPolicy),
    /// POMCP's settings: the policy plans online, on the model it is loaded with.
    Pomcp(PomcpConfig),
    /// `belief-tree`'s settings: the policy plans online, on the model it is loaded with.
    Online(OnlineConfig),
}

impl PolicyPayload {
    /// The kind of policy, in words.
    pub fn kind(&self) -> &'static str {
        match self {
            PolicyPayload::AlphaVectors(_) => "alpha vectors",
            PolicyPayload::JointAction(_) => "joint-action table",
            PolicyPayload::BeliefGrid(_) => "belief grid",
            PolicyPayload::Mdp(_) => "MDP greedy table",
            PolicyPayload::Pomcp(_) => "POMCP settings (online planner)",
            PolicyPayload::Online(_) => "online planner settings",
        }
    }

    /// Why this policy cannot act on `model`, if it cannot.
    fn misfit(&self, model: &Momdp) -> Option<String> {
        match self {
            PolicyPayload::AlphaVectors(table) => table.misfit(model),
            PolicyPayload::JointAction(p) => (!p.fits(model)).then(|| {
                format!(
                    "a joint-action table for {} observed parts and {} robot actions, and the \
                     model has {} and {}",
                    p.values().len(),
                    p.robot_actions(),
                    model.num_observed(),
                    model.num_actions()
                )
            }),
            PolicyPayload::BeliefGrid(g) => {
                let vertices = grid_vertices(model, g.resolution);
                (g.resolution == 0 || vertices != g.values.len() as u128).then(|| {
                    format!(
                        "{} grid values, and the model's grid at resolution {} has {vertices} \
                         vertices",
                        g.values.len(),
                        g.resolution
                    )
                })
            }
            PolicyPayload::Mdp(p) => (!p.fits(model)).then(|| {
                format!(
                    "an MDP table over {} states, and the model has {} states in {} observed \
                     parts",
                    p.values().len(),
                    model.num_states(),
                    model.num_observed()
                )
            }),
            PolicyPayload::Pomcp(config) => config.check().err().map(|e| e.to_string()),
            PolicyPayload::Online(config) => config.check().err().map(|e| e.to_string()),
        }
    }
}

impl From<&SolvedPolicy> for PolicyPayload {
    fn from(p: &SolvedPolicy) -> Self {
        match p {
            SolvedPolicy::AlphaVectors(p) => p.into(),
            SolvedPolicy::JointAction(p) => p.into(),
            SolvedPolicy::BeliefGrid(p) => p.into(),
            SolvedPolicy::Mdp(p) => p.into(),
            SolvedPolicy::Pomcp(p) => p.into(),
            SolvedPolicy::Online(p) => PolicyPayload::Online(p.config().clone()),
        }
    }
}

impl From<&AlphaVectorPolicy> for PolicyPayload {
    fn from(p: &AlphaVectorPolicy) -> Self {
        PolicyPayload::AlphaVectors(AlphaVectorTable::from_policy(p))
    }
}

impl From<&JointActionPolicy> for PolicyPayload {
    fn from(p: &JointActionPolicy) -> Self {
        PolicyPayload::JointAction(p.clone())
    }
}

impl From<&BeliefGridPolicy> for PolicyPayload {
    fn from(p: &BeliefGridPolicy) -> Self {
        PolicyPayload::BeliefGrid(p.to_values())
    }
}

impl From<&PomcpPolicy> for PolicyPayload {
    fn from(p: &PomcpPolicy) -> Self {
        PolicyPayload::Pomcp(p.config().clone())
    }
}

impl From<&MdpPolicy> for PolicyPayload {
    fn from(p: &MdpPolicy) -> Self {
        PolicyPayload::Mdp(p.clone())
    }
}

/// Alpha vectors in a flat form that is checked against the model when loaded: for each
/// observed part x its number of vectors, then every vector's action and values in order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AlphaVectorTable {
    /// The action at an observed part without vectors.
    pub fallback_action: u32,
    /// The number of vectors of each observed part.
    pub counts: Vec<u32>,
    /// The action of every vector.
    pub actions: Vec<u32>,
    /// The values of every vector, each over the hidden values of its x.
    pub values: Vec<f64>,
}

impl AlphaVectorTable {
    /// The table of a policy.
    pub fn from_policy(p: &AlphaVectorPolicy) -> Self {
        let v = &p.vectors;
        let mut table = AlphaVectorTable {
            fallback_action: p.fallback_action as u32,
            counts: Vec::with_capacity(v.num_observed()),
            actions: Vec::with_capacity(v.len()),
            values: Vec::new(),
        };
        for x in 0..v.num_observed() {
            table.counts.push(v.count(x) as u32);
            for (a, values) in v.vectors(x) {
                table.actions.push(a as u32);
                table.values.extend_from_slice(values);
            }
        }
        table
    }

    fn misfit(&self, model: &Momdp) -> Option<String> {
        let n_a = model.num_actions() as u32;
        if self.counts.len() != model.num_observed() {
            return Some(format!(
                "alpha vectors for {} observed parts, and the model has {}",
                self.counts.len(),
                model.num_observed()
            ));
        }
        let vectors: u64 = self.counts.iter().map(|&c| c as u64).sum();
        let values: u64 = (0..model.num_observed())
            .map(|x| self.counts[x] as u64 * model.hidden_len(x) as u64)
            .sum();
        if vectors != self.actions.len() as u64 || values != self.values.len() as u64 {
            return Some(format!(
                "{} vectors with {} values, and the counts call for {vectors} with {values}",
                self.actions.len(),
                self.values.len()
            ));
        }
        if let Some(a) = self
            .actions
            .iter()
            .chain([&self.fallback_action])
            .find(|&&a| a >= n_a)
        {
            return Some(format!("action {a}, and the model has {n_a} actions"));
        }
        None
    }

    /// The policy over `model`, or why it does not fit.
    pub fn to_policy(&self, model: &Momdp) -> Result<AlphaVectorPolicy, String> {
        if let Some(why) = self.misfit(model) {
            return Err(why);
        }
        let (mut k, mut at) = (0usize, 0usize);
        let vectors = AlphaVectors::from_fn(model, |x, push| {
            let len = model.hidden_len(x);
            for _ in 0..self.counts[x] {
                push(self.actions[k] as usize, &self.values[at..at + len]);
                k += 1;
                at += len;
            }
        });
        let mut policy = AlphaVectorPolicy::new(vectors);
        policy.fallback_action = self.fallback_action as usize;
        Ok(policy)
    }
}

/// Why a policy file was refused.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum PolicyFileError {
    /// No bytes at all.
    #[error("the policy file is empty")]
    Empty,
    /// The bytes do not start with [`MAGIC`].
    #[error("not a tandem policy file: it does not start with tandem's policy magic bytes")]
    NotAPolicyFile,
    /// The file ends early.
    #[error(
        "the policy file is truncated: it is {} long, but its {part} ends at byte {needed}",
        bytes(*len)
    )]
    Truncated {
        /// The bytes present.
        len: u64,
        /// `"header"` or `"payload"`.
        part: &'static str,
        /// Where that part ends.
        needed: u64,
    },
    /// A format version older than this crate reads (its solver settings and checksums
    /// differ): solve again.
    #[error(
        "format version {version} is older than this tandem, which reads format version {} \
         only: solve the model again to write a new file",
        FORMAT_VERSION
    )]
    OlderVersion {
        /// The file's version.
        version: u32,
    },
    /// A format version this crate does not know yet.
    #[error(
        "format version {version} is newer than this tandem, which reads up to {}",
        FORMAT_VERSION
    )]
    NewerVersion {
        /// The file's version.
        version: u32,
    },
    /// A checksum or a structural check failed.
    #[error("the policy file is damaged: {what}")]
    Damaged {
        /// What failed.
        what: String,
    },
    /// The payload is larger than [`DECODE_LIMIT`].
    #[error("the policy file's payload of {len} bytes exceeds the limit of {limit} bytes")]
    TooLarge {
        /// The payload length.
        len: u64,
        /// The limit.
        limit: usize,
    },
    /// The policy was solved for a model with another fingerprint.
    #[error(
        "this policy was solved for another model: the file's model fingerprint is \
         {file:016x}, this model's is {model:016x}"
    )]
    OtherModel {
        /// The fingerprint stored in the file.
        file: u64,
        /// The fingerprint of the model given.
        model: u64,
    },
    /// The fingerprints agree but the policy's shape does not fit the model.
    #[error("the policy does not fit this model: {what}")]
    DoesNotFit {
        /// What does not fit.
        what: String,
    },
}

/// "1 byte", "2 bytes".
fn bytes(n: u64) -> String {
    if n == 1 {
        "1 byte".to_string()
    } else {
        format!("{n} bytes")
    }
}

/// The file's bytes.
pub fn encode(file: &PolicyFile) -> Vec<u8> {
    let payload = bincode::serde::encode_to_vec(file, bincode::config::standard())
        .expect("every policy type serialises (no maps of unknown length, no foreign types)");
    assemble(FORMAT_VERSION, &payload)
}

/// Writes the file's bytes to `out`. (Writing to a temporary file and renaming it over the
/// target, so that a crash never leaves half a file, is up to the caller.)
pub fn write_to(file: &PolicyFile, mut out: impl Write) -> io::Result<()> {
    out.write_all(&encode(file))
}

/// Header and payload.
fn assemble(version: u32, payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(HEADER_LEN + payload.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&version.to_le_bytes());
    out.extend_from_slice(&(!version).to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&checksum(payload).to_le_bytes());
    let header_sum = checksum(&out);
    out.extend_from_slice(&header_sum.to_le_bytes());
    out.extend_from_slice(payload);
    out
}

/// Decodes a policy file and checks that it was solved for `model` and fits it.
pub fn decode(bytes: &[u8], model: &Momdp) -> Result<PolicyFile, PolicyFileError> {
    let file = decode_unchecked(bytes)?;
    check_model(&file, model)?;
    Ok(file)
}

fn check_model(file: &PolicyFile, model: &Momdp) -> Result<(), PolicyFileError> {
    let fingerprint = model.fingerprint();
    if file.fingerprint != fingerprint {
        return Err(PolicyFileError::OtherModel {
            file: file.fingerprint,
            model: fingerprint,
        });
    }
    match file.payload.misfit(model) {
        Some(what) => Err(PolicyFileError::DoesNotFit { what }),
        None => Ok(()),
    }
}

/// Decodes a policy file, checking its integrity but not which model it is for (to show
/// what a file holds without its model).
pub fn decode_unchecked(bytes: &[u8]) -> Result<PolicyFile, PolicyFileError> {
    let truncated = |part, needed: usize| PolicyFileError::Truncated {
        len: bytes.len() as u64,
        part,
        needed: needed as u64,
    };
    let damaged = |what: &str| PolicyFileError::Damaged {
        what: what.to_string(),
    };
    if bytes.is_empty() {
        return Err(PolicyFileError::Empty);
    }
    if bytes.len() < MAGIC.len() {
        return Err(if MAGIC.starts_with(bytes) {
            truncated("header", HEADER_LEN)
        } else {
            PolicyFileError::NotAPolicyFile
        });
    }
    if &bytes[..MAGIC.len()] != MAGIC {
        return Err(PolicyFileError::NotAPolicyFile);
    }
    if bytes.len() < PRELUDE_LEN {
        return Err(truncated("header", HEADER_LEN));
    }
    let version = u32::from_le_bytes(word(bytes, 13));
    if !version != u32::from_le_bytes(word(bytes, 17)) {
        return Err(damaged(
            "its format version field does not match its check copy",
        ));
    }
    if version > FORMAT_VERSION {
        return Err(PolicyFileError::NewerVersion { version });
    }
    if (1..FORMAT_VERSION).contains(&version) {
        return Err(PolicyFileError::OlderVersion { version });
    }
    if version == 0 {
        return Err(damaged("it claims format version 0, which never existed"));
    }
    if bytes.len() < HEADER_LEN {
        return Err(truncated("header", HEADER_LEN));
    }
    if checksum(&bytes[..37]) != u64::from_le_bytes(word(bytes, 37)) {
        return Err(damaged(
            "its header checksum does not match (a byte was changed)",
        ));
    }
    let len = u64::from_le_bytes(word(bytes, 21));
    if len > DECODE_LIMIT as u64 {
        return Err(PolicyFileError::TooLarge {
            len,
            limit: DECODE_LIMIT,
        });
    }
    let end = HEADER_LEN + len as usize;
    if bytes.len() < end {
        return Err(truncated("payload", end));
    }
    if bytes.len() > end {
        return Err(PolicyFileError::Damaged {
            what: format!(
                "it has {} after the end of its payload",
                self::bytes((bytes.len() - end) as u64)
            ),
        });
    }
    let payload = &bytes[HEADER_LEN..];
    if checksum(payload) != u64::from_le_bytes(word(bytes, 29)) {
        return Err(damaged(
            "its payload checksum does not match (a byte was changed)",
        ));
    }
    let config = bincode::config::standard().with_limit::<DECODE_LIMIT>();
    let (file, used): (PolicyFile, usize) = bincode::serde::decode_from_slice(payload, config)
        .map_err(|e| PolicyFileError::Damaged {
            what: format!("its payload does not decode ({e})"),
        })?;
    if used != payload.len() {
        return Err(damaged("its payload has bytes left over after the policy"));
    }
    Ok(file)
}

/// `N` bytes of `bytes` at `at` (the caller checked the length).
fn word<const N: usize>(bytes: &[u8], at: usize) -> [u8; N] {
    let mut out = [0u8; N];
    out.copy_from_slice(&bytes[at..at + N]);
    out
}

/// The checksum of policy files: [`Checksum64::of_bytes`].
pub fn checksum(bytes: &[u8]) -> u64 {
    Checksum64::of_bytes(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A payload that passes every checksum but claims a vector of 2^60 elements must be
    /// refused without allocating for it.
    #[test]
    fn a_checksummed_payload_claiming_a_huge_vector_is_refused_without_allocating() {
        // PolicyFile starts with the solver name, a length-prefixed string: bincode's varint
        // marker 253 announces a u64 length.
        let mut payload = vec![253u8];
        payload.extend_from_slice(&(1u64 << 60).to_le_bytes());
        payload.extend_from_slice(b"qmdp");
        let bytes = assemble(FORMAT_VERSION, &payload);
        let err = decode_unchecked(&bytes).unwrap_err();
        assert!(
            matches!(err, PolicyFileError::Damaged { .. }),
            "unexpected error: {err}"
        );
    }

    #[test]
    fn the_checksum_sees_every_single_byte_change() {
        let base: Vec<u8> = (0..37u8).collect();
        let sum = checksum(&base);
        for i in 0..base.len() {
            for delta in [1u8, 0x80, 0xff] {
                let mut b = base.clone();
                b[i] ^= delta;
                assert_ne!(checksum(&b), sum, "byte {i} xor {delta:#x}");
            }
        }
    }
}
