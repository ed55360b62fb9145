//! The stable-Rust campaign: a seeded loop that mutates the seed corpus
//! ([`crate::mutate`]), runs the target on every input, catches panics and
//! tallies outcomes. Reproducible: the same target, seed and count give
//! the same inputs.

use std::collections::BTreeMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::mutate::mutate;
use crate::{Outcome, Target};

/// A panic: the input and what it said.
#[derive(Clone, Debug)]
pub struct Crash {
    /// The input.
    pub input: Vec<u8>,
    /// The panic message.
    pub message: String,
}

/// What a campaign did.
#[derive(Clone, Debug, Default)]
pub struct Report {
    /// Inputs run (seeds included).
    pub executions: u64,
    /// How many inputs got each outcome.
    pub outcomes: BTreeMap<Outcome, u64>,
    /// Panicking inputs (the first few).
    pub crashes: Vec<Crash>,
    /// Panics in all.
    pub crash_count: u64,
    /// Wall time.
    pub elapsed: Duration,
}

/// Crashing inputs kept per campaign.
const KEEP_CRASHES: usize = 8;

/// Runs `target` on its seeds, then on `iterations` mutants of them (and
/// of inputs that reached a new outcome, which join the corpus), calling
/// `tick` after each.
pub fn run(target: &Target, iterations: u64, seed: u64, mut tick: impl FnMut(&Report)) -> Report {
    let mut corpus = (target.seeds)();
    let max_len = corpus.iter().map(Vec::len).max().unwrap_or(0).max(4096) * 2;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut report = Report::default();
    let start = Instant::now();
    // A panic is the finding: keep the default hook from printing each one.
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let one = |input: &[u8], report: &mut Report| -> Option<Outcome> {
        report.executions += 1;
        match catch_unwind(AssertUnwindSafe(|| (target.run)(input))) {
            Ok(outcome) => {
                let count = report.outcomes.entry(outcome.clone()).or_insert(0);
                *count += 1;
                (*count == 1).then_some(outcome)
            }
            Err(panic) => {
                report.crash_count += 1;
                if report.crashes.len() < KEEP_CRASHES {
                    let message = panic
                        .downcast_ref::<String>()
                        .cloned()
                        .or_else(|| panic.downcast_ref::<&str>().map(|s| (*s).to_owned()))
                        .unwrap_or_default();
                    report.crashes.push(Crash {
                        input: input.to_vec(),
                        message,
                    });
                }
                None
            }
        }
    };
    for s in corpus.clone() {
        one(&s, &mut report);
    }
    for _ in 0..iterations {
        let mut input = corpus[rng.random_range(0..corpus.len())].clone();
        let other = &corpus[rng.random_range(0..corpus.len())];
        mutate(&mut rng, &mut input, other, max_len);
        if one(&input, &mut report).is_some() {
            corpus.push(input);
        }
        tick(&report);
    }
    std::panic::set_hook(hook);
    report.elapsed = start.elapsed();
    report
}
