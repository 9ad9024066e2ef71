//! Unit tests of the simulation's options, labels and results.

use super::*;

#[test]
fn options_validation_names_field_value_rule() {
    let bad = SimOptions {
        rtol: 0.0,
        until: Until::FirstStick,
        ..SimOptions::default()
    };
    let e = bad.validate().unwrap_err();
    assert!(e.to_string().contains("`rtol` = 0"), "{e}");
    let bad = SimOptions {
        horizon: f64::INFINITY,
        until: Until::FirstStick,
        ..SimOptions::default()
    };
    assert!(matches!(
        bad.validate(),
        Err(SimError::Option {
            field: "horizon",
            ..
        })
    ));
    let bad = SimOptions {
        sample_dt: Some(1e-9),
        until: Until::FirstStick,
        ..SimOptions::default()
    };
    assert!(matches!(
        bad.validate(),
        Err(SimError::Option {
            field: "sample_dt",
            ..
        })
    ));
    let bad = SimOptions {
        max_steps: 0,
        until: Until::FirstStick,
        ..SimOptions::default()
    };
    assert!(matches!(
        bad.validate(),
        Err(SimError::Option {
            field: "max_steps",
            ..
        })
    ));
    assert!(SimOptions::default().validate().is_ok());
    let e = Perturbation::Offsets {
        dx: 0.0,
        dv: f64::NAN,
        dw: 0.0,
    }
    .validate()
    .unwrap_err();
    assert!(e.to_string().contains("`dv` = NaN"), "{e}");
    let e = Perturbation::Eigenvector { amplitude: 0.0 }
        .validate()
        .unwrap_err();
    assert!(e.to_string().contains("must be nonzero"), "{e}");
    assert!(Perturbation::Eigenvector { amplitude: -1e-4 }
        .validate()
        .is_ok());
    let loose = SimOptions {
        rtol: 0.05,
        until: Until::FirstStick,
        ..SimOptions::default()
    };
    assert!(matches!(
        loose.validate(),
        Err(SimError::Option { field: "rtol", .. })
    ));
}

#[test]
fn names_and_labels() {
    assert_eq!(
        state_names(3),
        vec!["x", "v", "theta", "w", "a1", "b1", "b2"]
    );
    assert_eq!(
        serde_json::to_string(&Outcome::BounceFirst).unwrap(),
        "\"bounce_first\""
    );
    assert_eq!(
        serde_json::to_string(&Outcome::StickFirst).unwrap(),
        "\"stick_first\""
    );
    assert_eq!(serde_json::to_string(&Outcome::None).unwrap(), "\"none\"");
    assert_eq!(
        serde_json::to_string(&Outcome::Failed).unwrap(),
        "\"failed\""
    );
    assert_eq!(
        serde_json::to_string(&EventKind::Recontact).unwrap(),
        "\"recontact\""
    );
    for (o, s) in [
        (Outcome::BounceFirst, "bounce_first"),
        (Outcome::StickFirst, "stick_first"),
        (Outcome::None, "none"),
        (Outcome::Failed, "failed"),
    ] {
        assert_eq!(o.as_str(), s);
    }
}
