//! Shared helpers of tandem's end-to-end and snapshot tests.
//!
//! The standard `.pomdp` benchmark problems live outside the repository, in
//! `../shared/pomdp/` beside the clone (or wherever `TANDEM_SHARED_POMDP` points). Tests
//! that need them call [`shared_pomdp`] and skip, saying so on stderr, when they are absent.

use std::path::PathBuf;

/// The directory holding the shared `.pomdp` benchmarks, if it exists.
pub fn shared_pomdp_dir() -> Option<PathBuf> {
    let dir = match std::env::var_os("TANDEM_SHARED_POMDP") {
        Some(d) => PathBuf::from(d),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/pomdp"),
    };
    dir.is_dir().then_some(dir)
}

/// The path of one shared benchmark file, or `None` (with a note on stderr that the
/// calling test skips) when the shared directory is absent.
pub fn shared_pomdp(file: &str) -> Option<PathBuf> {
    match shared_pomdp_dir() {
        Some(dir) => Some(dir.join(file)),
        None => {
            eprintln!(
                "SKIPPED: ../shared/pomdp/{file} is not beside this clone \
                 (set TANDEM_SHARED_POMDP to its directory to run this test)"
            );
            None
        }
    }
}

/// The shared benchmark files with their reference values (from `../shared/pomdp/README.md`).
pub struct Reference {
    /// The file name.
    pub file: &'static str,
    /// States, actions, observations.
    pub sizes: (usize, usize, usize),
    /// The discount.
    pub discount: f64,
    /// QMDP V(b0), where listed.
    pub qmdp: Option<f64>,
    /// Fast informed bound V(b0), where listed.
    pub fib: Option<f64>,
    /// The best blind policy's value, where listed.
    pub blind: Option<f64>,
    /// The optimal value, where listed.
    pub optimal: Option<f64>,
}

/// Every shared benchmark file.
pub const REFERENCES: &[Reference] = &[
    Reference {
        file: "tiger.95.POMDP",
        sizes: (2, 3, 2),
        discount: 0.95,
        qmdp: Some(189.0),
        fib: Some(87.1795),
        blind: Some(-20.0),
        optimal: Some(19.37),
    },
    Reference {
        file: "Tiger.pomdp",
        sizes: (2, 3, 2),
        discount: 0.95,
        qmdp: None,
        fib: None,
        blind: None,
        optimal: Some(19.37),
    },
    Reference {
        file: "tiger.aaai.POMDP",
        sizes: (2, 3, 2),
        discount: 0.75,
        qmdp: Some(29.0),
        fib: Some(14.8571),
        blind: Some(-4.0),
        optimal: None,
    },
    Reference {
        file: "1d.POMDP",
        sizes: (4, 2, 2),
        discount: 0.75,
        qmdp: Some(1.6452),
        fib: Some(1.4706),
        blind: Some(0.8140),
        optimal: None,
    },
    Reference {
        file: "4x3.95.POMDP",
        sizes: (11, 4, 6),
        discount: 0.95,
        qmdp: Some(2.3330),
        fib: Some(2.1119),
        blind: Some(-0.5891),
        optimal: None,
    },
    Reference {
        file: "shuttle.95.POMDP",
        sizes: (8, 3, 5),
        discount: 0.95,
        qmdp: Some(32.8897),
        fib: Some(32.8897),
        blind: Some(0.0),
        optimal: None,
    },
    Reference {
        file: "concert.POMDP",
        sizes: (2, 3, 2),
        discount: 1.0,
        qmdp: None,
        fib: None,
        blind: None,
        optimal: None,
    },
    Reference {
        file: "Hallway.pomdp",
        sizes: (60, 5, 21),
        discount: 0.95,
        qmdp: Some(1.4590),
        fib: Some(1.2894),
        blind: Some(0.0472),
        optimal: None,
    },
    Reference {
        file: "RockSample_4_4.pomdp",
        sizes: (257, 9, 2),
        discount: 0.95,
        qmdp: Some(22.4101),
        fib: Some(22.4101),
        blind: Some(8.5738),
        optimal: Some(17.92),
    },
    Reference {
        file: "RockSample_5_5.pomdp",
        sizes: (801, 10, 2),
        discount: 0.95,
        qmdp: Some(24.1538),
        fib: Some(24.1538),
        blind: Some(8.1451),
        optimal: None,
    },
];
