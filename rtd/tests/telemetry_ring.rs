//! Properties of the SPSC ring over many seeded random interleavings of two threads.

use rtd::telemetry::ring;

/// xorshift64*: a tiny seeded generator (no dependency).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// Sometimes yields, sometimes spins a little: shuffles the interleaving.
    fn pause(&mut self) {
        match self.next() % 8 {
            0 => std::thread::yield_now(),
            1 | 2 => {
                for _ in 0..(self.next() % 64) {
                    std::hint::spin_loop();
                }
            }
            _ => {}
        }
    }
}

#[derive(Clone, Copy)]
struct Item {
    seq: u64,
    check: u64,
    payload: [u64; 6],
}

fn item(seq: u64) -> Item {
    Item {
        seq,
        check: seq.wrapping_mul(0x9E37_79B9_7F4A_7C15),
        payload: [seq; 6],
    }
}

fn assert_intact(it: &Item) {
    assert_eq!(
        it.check,
        it.seq.wrapping_mul(0x9E37_79B9_7F4A_7C15),
        "torn item {}",
        it.seq
    );
    assert!(
        it.payload.iter().all(|&p| p == it.seq),
        "torn payload {}",
        it.seq
    );
}

/// A producer that retries when full loses nothing: the consumer sees 0..n in order, intact.
#[test]
fn no_loss_and_order_kept_when_the_producer_retries() {
    for seed in 1..=40u64 {
        let cap = [1, 2, 3, 8, 64][seed as usize % 5];
        let n = 3000u64;
        let (mut p, mut c) = ring::channel::<Item>(cap);
        let prod = std::thread::spawn(move || {
            let mut rng = Rng(seed * 7919);
            let mut refused = 0u64;
            for s in 0..n {
                while !p.push(&item(s)) {
                    refused += 1;
                    std::thread::yield_now();
                }
                rng.pause();
            }
            (refused, p.dropped())
        });
        let mut rng = Rng(seed * 104_729 + 1);
        let mut expect = 0u64;
        while expect < n {
            match c.pop() {
                Some(it) => {
                    assert_intact(&it);
                    assert_eq!(it.seq, expect, "seed {seed}: out of order");
                    expect += 1;
                }
                None => std::thread::yield_now(),
            }
            rng.pause();
        }
        let (refused, dropped) = prod.join().unwrap();
        assert_eq!(refused, dropped, "seed {seed}: every refusal is counted");
        assert_eq!(c.pop().map(|i| i.seq), None, "seed {seed}: nothing extra");
    }
}

/// A producer that never retries: what arrives is an increasing subsequence, intact, and
/// received + dropped = pushed (nothing vanishes silently). A value is dropped only when full.
#[test]
fn drops_only_when_full_and_counts_them() {
    for seed in 1..=40u64 {
        let cap = [1, 4, 16][seed as usize % 3];
        let n = 4000u64;
        let (mut p, mut c) = ring::channel::<Item>(cap);
        let prod = std::thread::spawn(move || {
            let mut rng = Rng(seed * 31 + 5);
            let mut accepted = Vec::with_capacity(n as usize);
            for s in 0..n {
                if p.push(&item(s)) {
                    accepted.push(s);
                }
                rng.pause();
            }
            (accepted, p.dropped())
        });
        let mut rng = Rng(seed * 17 + 3);
        let mut got = Vec::new();
        loop {
            match c.pop() {
                Some(it) => {
                    assert_intact(&it);
                    got.push(it.seq);
                }
                None if prod.is_finished() && c.is_empty() => break,
                None => std::thread::yield_now(),
            }
            rng.pause();
        }
        let (accepted, dropped) = prod.join().unwrap();
        while let Some(it) = c.pop() {
            got.push(it.seq);
        }
        assert_eq!(
            got, accepted,
            "seed {seed}: exactly the accepted values, in order"
        );
        assert_eq!(got.len() as u64 + dropped, n, "seed {seed}");
    }
}

/// Single-threaded model check: the ring behaves as a bounded FIFO under random push/pop.
#[test]
fn matches_a_bounded_fifo_model() {
    for seed in 1..=200u64 {
        let mut rng = Rng(seed);
        let cap = 1usize << (seed % 5);
        let (mut p, mut c) = ring::channel::<u64>(cap);
        let mut model = std::collections::VecDeque::new();
        let mut next = 0u64;
        for _ in 0..500 {
            if rng.next().is_multiple_of(2) {
                let ok = p.push(&next);
                assert_eq!(ok, model.len() < cap, "seed {seed}: push refused iff full");
                if ok {
                    model.push_back(next);
                }
                next += 1;
            } else {
                assert_eq!(c.pop(), model.pop_front(), "seed {seed}");
            }
            assert_eq!(c.len(), model.len());
        }
    }
}
