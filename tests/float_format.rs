//! The result files' float text (`io::output::write_float`): the same bytes as Rust's
//! `{:?}`, which the files held before it, and a bit-exact round trip.

use springnet::io::output::write_float;

fn text(value: f64) -> String {
    let mut out = Vec::new();
    write_float(&mut out, value);
    String::from_utf8(out).expect("ASCII")
}

fn check(value: f64) {
    let written = text(value);
    assert_eq!(
        written,
        format!("{value:?}"),
        "bits {:#018x}",
        value.to_bits()
    );
    if value.is_nan() {
        assert!(written.parse::<f64>().expect("NaN parses").is_nan());
    } else {
        let back: f64 = written.parse().expect("a float");
        assert_eq!(back.to_bits(), value.to_bits(), "{written}");
    }
}

#[test]
fn the_boundaries_of_each_notation() {
    for v in [
        0.0,
        -0.0,
        1.0,
        100.0,
        0.1,
        0.3,
        2.0 / 3.0,
        1e-4,
        9.999999999999999e-5,
        1.5e-4,
        1e-5,
        1.234e-5,
        9.99e-6,
        1e-6,
        1e-7,
        -9.810000000000001e-6,
        1e15,
        9.999999999999998e15,
        1e16,
        1.5e16,
        1e21,
        1e22,
        123456.789,
        -2.5e-300,
        f64::MAX,
        f64::MIN,
        f64::MIN_POSITIVE,
        5e-324,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
    ] {
        check(v);
    }
}

#[test]
fn every_power_of_ten_and_its_neighbours() {
    for e in -324..=308 {
        let v: f64 = format!("1e{e}").parse().expect("a power of ten");
        for w in [
            v,
            f64::from_bits(v.to_bits().wrapping_add(1)),
            f64::from_bits(v.to_bits().wrapping_sub(1)),
        ] {
            check(w);
            check(-w);
        }
    }
}

/// A small xorshift generator: the same cases on every run.
fn xorshift(state: &mut u64) -> u64 {
    *state ^= *state << 13;
    *state ^= *state >> 7;
    *state ^= *state << 17;
    *state
}

#[test]
fn random_bit_patterns_and_typical_values() {
    let mut state = 0x9e37_79b9_7f4a_7c15_u64;
    for _ in 0..1_000_000 {
        // Any float at all.
        check(f64::from_bits(xorshift(&mut state)));
        // Positions and energies of the size results hold: ±1e-6 … 1e6.
        let unit = (xorshift(&mut state) >> 11) as f64 / (1u64 << 53) as f64;
        let exponent = (xorshift(&mut state) % 13) as i32 - 6;
        check((unit - 0.5) * 10f64.powi(exponent));
        // Few significant bits, where a tie between two 17-digit decimals can occur
        // (1866680.71337890625 is one).
        let r = xorshift(&mut state);
        let bits = (r % 40) as u32 + 1;
        let odd = ((r >> 20) & ((1 << bits) - 1)) | 1;
        let scale = ((r >> 8) % 120) as i32 - 80;
        check(odd as f64 * 2f64.powi(scale));
    }
    check(-1866680.7133789063);
}
