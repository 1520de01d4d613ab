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
    assert_eq!(e, "bad.toml: parameter[0].sd: -1: allowed is a number > 0");

    let e = error_of(&format!(
        "{HEAD}[[parameter]]\nkey = \"vehicle.hydrodynamics.kd0\"\ndistribution = \"uniform\"\nmin = 1.0\nmax = 2.0\n"
    ));
    assert!(e.starts_with("bad.toml: parameter[0].key: "), "{e}");
    assert!(e.contains("no key \"kd0\"") && e.contains("k_d0"), "{e}");

    let e = error_of(&format!(
        "{HEAD}[[parameter]]\nkey = \"vehicle.hydrodynamics.k_d0\"\ndistribution = \"uniform\"\nmin = 2.0\nmax = 1.0\n"
    ));
    assert_eq!(
        e,
        "bad.toml: parameter[0].max: 1: allowed is a number > min (2)"
    );

    const PARAM: &str = "[[parameter]]\nkey = \"vehicle.hydrodynamics.k_d0\"\ndistribution = \"uniform\"\nmin = 1.0\nmax = 2.0\n";
    let e = error_of(&format!(
        "{}{PARAM}",
        HEAD.replace("monte-carlo", "montecarlo")
    ));
    assert!(
        e.starts_with("bad.toml: sweep.method: \"montecarlo\": allowed are"),
        "{e}"
    );

    let e = error_of(&format!(
        "{}{PARAM}",
        HEAD.replace("members = 10", "members = 0")
    ));
    assert!(
        e.contains("sweep.members: 0: allowed is 1 to 100000000"),
        "{e}"
    );

    let e = error_of(&format!(
        "{HEAD}[[parameter]]\nkey = \"params.PIT_KQ\"\ndistribution = \"uniform\"\nmin = 0.0\nmax = 1.0\n"
    ));
    assert!(
        e.contains("parameter[0].key") && e.contains("not a flight-software parameter"),
        "{e}"
    );

    let e = error_of(&format!(
        "{HEAD}{PARAM}[[metric]]\nname = \"d\"\nkind = \"final\"\ncolumn = \"depth\"\n"
    ));
    assert!(e.starts_with("bad.toml: metric[0].column: \"depth\" is not a column; allowed are time_s, x_m, depth_m"), "{e}");

    let e = error_of("[sweep]\nname = \"bad\"\nmethod = \"grid\"\nsede = 3\n");
    assert!(e.starts_with("bad.toml: (syntax): "), "{e}");
    assert!(e.contains("sede"), "{e}");
}
