//! Tests over the whole registry: every inverse says the truth about itself (right inverse or
//! not, the quantities it needs), and `docs/cli.md` lists every registered inverse.

use nalgebra::{DMatrix, DVector, SVector};

use super::{Algorithm, Quantities};
use crate::method::algorithm::{DcVariant, Family, PinvVariant, Variant};
use crate::method::basis::FourierBasis;
use crate::method::integration::{Extras, Integrator};
use crate::method::inverse::Damping;
use crate::numerics::spd::SpdFactor;
use crate::systems::ball::RollingBall;

fn lcg(seed: &mut u64) -> f64 {
    *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

/// The ball's integrator evaluated with `extras` at a random λ (from `seed`), and G0.
fn evaluated(seed: u64, extras: Extras) -> (Integrator<5, 2, 3>, SpdFactor) {
    let basis = FourierBasis::new(2, 2, 2.0);
    let mut it = Integrator::<5, 2, 3>::new(basis, 300);
    let mut s = seed;
    let mut lambda = DVector::from_fn(basis.len(), |_, _| 0.5 * lcg(&mut s));
    lambda[0] += 1.0;
    let q0 = SVector::<f64, 5>::new(0.0, 0.0, 0.0, 1.1, 0.0);
    it.evaluate(&RollingBall::default(), &q0, &lambda, extras).unwrap();
    let gram = SpdFactor::new(&basis.gram(300), "G0").unwrap();
    (it, gram)
}

#[test]
fn run_words_and_json_names_are_distinct_and_read_back() {
    for (i, a) in Algorithm::ALL.into_iter().enumerate() {
        for b in &Algorithm::ALL[i + 1..] {
            assert_ne!(a.as_str(), b.as_str(), "two inverses share a run word");
            assert!(a.family() != b.family() || a.variant() != b.variant(), "{a} and {b} share their JSON names");
        }
        assert_eq!(a.as_str().parse::<Algorithm>(), Ok(a));
        assert_eq!(Family::named(a.family().as_str()), Some(a.family()));
        assert_eq!(Variant::named(a.variant().as_str()), Some(a.variant()));
        assert_eq!(Algorithm::of_names(a.family(), a.variant()), Some(a));
        // A run word that is not its family's name resolves to itself whatever the choices.
        if a.as_str() != a.key() {
            assert_eq!(a.resolve(&[Algorithm::PinvEuclidean, Algorithm::DcRestricted]), a);
        }
    }
    assert!("newton".parse::<Algorithm>().is_err());
    assert_eq!(Family::named("newton"), None);
}

#[test]
fn the_flags_pinv_and_dc_take_their_familys_variants() {
    // `--pinv l2|euclidean` and `--dc projected|restricted`, as before the registry.
    assert_eq!(PinvVariant::NAMES, ["l2", "euclidean"]);
    assert_eq!(DcVariant::NAMES, ["projected", "restricted"]);
    for v in PinvVariant::all() {
        assert_eq!(v.as_str().parse::<PinvVariant>(), Ok(v));
        assert_eq!(Algorithm::Pinv.resolve(&[v.algorithm(), Algorithm::Dc]), v.algorithm());
    }
    for v in DcVariant::all() {
        assert_eq!(v.to_string().parse::<DcVariant>(), Ok(v));
        assert_eq!(Algorithm::Dc.resolve(&[Algorithm::Pinv, v.algorithm()]), v.algorithm());
    }
    let e = "projected".parse::<PinvVariant>().unwrap_err().to_string();
    assert_eq!(e, "'projected' is not one of l2, euclidean");
}

#[test]
fn every_inverse_says_truly_whether_it_is_a_right_inverse() {
    for seed in [3, 17, 40] {
        let (it, gram) = evaluated(seed, Extras::ALL);
        let q = Quantities::of(&it, &gram);
        for a in Algorithm::ALL {
            let inv = a.inverse().sharp(&q, Damping::None).unwrap();
            let off = (&it.jacobian * &inv.matrix - DMatrix::<f64>::identity(3, 3)).abs().max();
            if a.inverse().is_right_inverse() {
                assert!(off < 1e-9, "{a}: says J J# = I, but ‖J J# − I‖ = {off:e}");
            } else {
                assert!(off > 1e-6, "{a}: says J J# ≠ I, but ‖J J# − I‖ = {off:e}");
            }
        }
    }
}

#[test]
fn every_inverse_needs_no_more_than_it_says() {
    // J# from an evaluation with only the declared quantities is J# from one with all of them:
    // an inverse that read an undeclared quantity would read zeros.
    for a in Algorithm::ALL {
        let (all, gram) = evaluated(23, Extras::ALL);
        let (own, _) = evaluated(23, a.inverse().needs());
        let want = a.inverse().sharp(&Quantities::of(&all, &gram), Damping::None).unwrap().matrix;
        let got = a.inverse().sharp(&Quantities::of(&own, &gram), Damping::None).map(|s| s.matrix);
        let rel = got.as_ref().map(|g| (g - &want).norm() / want.norm());
        assert!(rel.as_ref().is_ok_and(|r| *r < 1e-12), "{a} with its needs {:?}: {rel:?}", a.inverse().needs());
    }
}

/// The table of inverses in `docs/cli.md`, under its heading: every registered inverse, one
/// row each ([`Algorithm::cli_row`]), in the registry's order.
#[test]
fn docs_cli_lists_every_registered_inverse() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/cli.md");
    let text = std::fs::read_to_string(&path).unwrap();
    let section = text.split("\n## Inverses\n").nth(1).expect("docs/cli.md has a section '## Inverses'");
    let rows: Vec<&str> = section
        .lines()
        .skip_while(|l| !l.starts_with('|'))
        .take_while(|l| l.starts_with('|'))
        .skip(2) // the header and its rule
        .collect();
    let want: Vec<String> = Algorithm::ALL.iter().map(|a| a.cli_row()).collect();
    assert_eq!(rows, want, "docs/cli.md's table of inverses should read:\n{}", want.join("\n"));
}
