//! A bad spec is refused before anything runs, naming the file, the field and what is
//! allowed.

use std::path::Path;

use sepiida_sweep::Spec;

fn error_of(text: &str) -> String {
    Spec::from_toml_str(text, "bad.toml", Path::new("."))
        .unwrap_err()
        .to_string()
}

const HEAD: &str = "[sweep]\nname = \"bad\"\nmethod = \"monte-carlo\"\nmembers = 10\nscenario = \"fig15-pwm-staircase\"\n";

#[test]
fn errors_name_the_file_the_field_and_the_allowed_range() {
    let e = error_of(&format!(
        "{HEAD}[[parameter]]\nkey = \"vehicle.hydrodynamics.k_d0\"\ndistribution = \"normal\"\nmean = 4.0\nsd = -1.0\n"
    ));
    assert_eq!(
        e,
        "sweep spec bad.toml: `parameter[0].sd` = -1 is not allowed: (0, ∞)"
    );

    let e = error_of(&format!(
        "{HEAD}[[parameter]]\nkey = \"vehicle.hydrodynamics.kd0\"\ndistribution = \"uniform\"\nmin = 1.0\nmax = 2.0\n"
    ));
    assert!(
        e.starts_with(
            "sweep spec bad.toml: `parameter[0].key` = \"vehicle.hydrodynamics.kd0\" is not \
             allowed: a key path to a number of the vehicle file (no key \"kd0\" here; the keys \
             are "
        ),
        "{e}"
    );
    assert!(e.contains("k_d0"), "{e}");

    let e = error_of(&format!(
        "{HEAD}[[parameter]]\nkey = \"vehicle.hydrodynamics.k_d0\"\ndistribution = \"uniform\"\nmin = 2.0\nmax = 1.0\n"
    ));
    assert_eq!(
        e,
        "sweep spec bad.toml: `parameter[0].max` = 1 is not allowed: (2, ∞) (more than min)"
    );

    const PARAM: &str = "[[parameter]]\nkey = \"vehicle.hydrodynamics.k_d0\"\ndistribution = \"uniform\"\nmin = 1.0\nmax = 2.0\n";
    let e = error_of(&format!(
        "{}{PARAM}",
        HEAD.replace("monte-carlo", "montecarlo")
    ));
    assert_eq!(
        e,
        "sweep spec bad.toml: `sweep.method` = \"montecarlo\" is not allowed: one of \"grid\", \
         \"monte-carlo\", \"latin-hypercube\""
    );

    let e = error_of(&format!(
        "{}{PARAM}",
        HEAD.replace("members = 10", "members = 0")
    ));
    assert_eq!(
        e,
        "sweep spec bad.toml: `sweep.members` = 0 is not allowed: [1, 100000000]"
    );

    let e = error_of(&format!(
        "{HEAD}[[parameter]]\nkey = \"params.PIT_KQ\"\ndistribution = \"uniform\"\nmin = 0.0\nmax = 1.0\n"
    ));
    assert_eq!(
        e,
        "sweep spec bad.toml: `parameter[0].key` = \"params.PIT_KQ\" is not allowed: params. \
         and a flight-software parameter: see `sepiida params list`"
    );

    let e = error_of(&format!(
        "{HEAD}{PARAM}[[metric]]\nname = \"d\"\nkind = \"final\"\ncolumn = \"depth\"\n"
    ));
    assert!(
        e.starts_with(
            "sweep spec bad.toml: `metric[0].column` = \"depth\" is not allowed: one of \
             \"time_s\", \"x_m\", \"depth_m\""
        ),
        "{e}"
    );

    let e = error_of("[sweep]\nname = \"bad\"\nmethod = \"grid\"\nsede = 3\n");
    assert!(e.starts_with("sweep spec bad.toml: "), "{e}");
    assert!(e.contains("sede"), "{e}");

    // A base file's own error keeps its form, after the spec and the file.
    let e = error_of(&format!(
        "{}{PARAM}",
        HEAD.replace("members = 10", "members = 10\nparams = \"p.toml\"")
    ));
    assert!(
        e.starts_with("sweep spec bad.toml: parameter file ./p.toml: cannot read the file: "),
        "{e}"
    );
}
