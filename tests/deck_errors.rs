//! Deck validation: every bad input gives an error naming the key and the problem, never a panic.

mod common;

use flapsweep::deck::Deck;

/// The roll-up deck with one line replaced (or appended when `from` is empty).
fn variant(from: &str, to: &str) -> String {
    let base = common::deck_text("rollup.toml");
    if from.is_empty() {
        return format!("{base}\n{to}\n");
    }
    assert!(base.contains(from), "the base deck must contain {from:?}");
    base.replacen(from, to, 1)
}

fn error_of(text: &str) -> String {
    match Deck::parse(text).and_then(|d| d.build()) {
        Ok(_) => panic!("deck should have been rejected:\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn errors_name_the_key_and_the_problem() {
    let cases: &[(&str, &str, &[&str])] = &[
        ("load_steps = 20", "load_steps = 20\nsolver = 3", &["unknown field", "solver"]),
        ("type = \"static\"", "type = \"transient\"", &["analysis: unknown variant `transient`", "expected"]),
        ("EI2 = 100.0\n", "", &["section.EI2", "missing"]),
        ("EA = 1e4", "EA = -1e4", &["section.EA", "positive"]),
        ("b = \"spar:root\"", "b = \"wing:root\"", &["joint[0].b", "no beam named 'wing'"]),
        ("at = \"spar:s=5.0\"", "at = \"spar:s=12.0\"", &["probe[1].at", "outside", "length 10"]),
        ("at = \"spar:s=5.0\"", "at = \"spar:middle\"", &["probe[1].at", "BEAM:s="]),
        ("load_steps = 20", "load_steps = 0", &["analysis.load_steps", "at least 1"]),
        ("load_steps = 20", "load_steps = 20\ndt = 0.1", &["analysis: unknown field `dt`"]),
        ("load_steps = 20", "load_steps = -20", &["load_steps = -20", "usize"]),
        ("section_axis2 = [0, 1, 0]", "section_axis2 = [1, 0, 0]", &["section_axis2", "parallel"]),
        ("section_axis2 = [0, 1, 0]", "section_axis2 = [0, 1, 0]\ntwist_deg = [0, 10, 20]", &["twist_deg", "one value per key point (2)"]),
        ("elements = 10", "elements = 0", &["elements", "at least 1"]),
        ("type = \"clamp\"", "type = \"weld\"", &["joint[0]: unknown variant `weld`", "expected"]),
        ("type = \"clamp\"", "type = \"clamp\"\naxis = [0, 0, 1]", &["joint[0]: unknown field `axis`"]),
        ("type = \"clamp\"", "type = \"clamp\"\nat = [0, 0]", &["at = [0, 0]", "length 3"]),
        ("type = \"clamp\"", "type = \"revolute\"", &["joint[0].axis", "required"]),
        ("a = \"ground\"", "a = \"spar:tip\"", &["joint[0].a", "clamp attaches to \"ground\""]),
        ("moment = [0.0, 0.0, 62.83185307179586]", "follower = true", &["load[0]", "force` or `moment"]),
        ("name = \"mid\"", "name = \"tip\"", &["probe[1].name", "used twice"]),
        ("name = \"spar\"", "name = \"spar:x\"", &["beam[0].name", "not a usable name"]),
        ("mass_per_length = 1.0", "mass_per_length = 1.0\nstiffness = [[1,0,0,0,0,0],[0,1,0,0,0,0],[0,0,1,0,0,0],[0,0,0,1,0,0],[0,0,0,0,1,0],[0,0,0,0,0,1]]", &["section", "not both"]),
        ("elements = 10", "elements = 10\narc = { center = [0, 1, 0], start = [0, 0, 0], sweep_deg = 90, normal = [0, 0, 1] }", &["points", "arc", "not both"]),
        ("", "[[body]]\nname = \"hub\"\nmass = 1.0\ninertia = [1.0, -1.0, 1.0]\nposition = [0, 0, 0]", &["body[0] 'hub'.inertia", "positive definite"]),
        ("", "[[body]]\nname = \"spar\"\nmass = 1.0\ninertia = [1.0, 1.0, 1.0]\nposition = [0, 0, 0]", &["body[0].name", "already used by beam[0]"]),
        ("", "[[load]]\nat = \"spar:tip\"\nforce = [1, 0, 0]\ntime = { kind = \"table\", points = [[0.0, 0.0], [0.0, 1.0]] }", &["load[1].time.points", "increase strictly"]),
        ("", "[[load]]\nat = \"spar:tip\"\nforce = [1, 0, 0]\ntime = { kind = \"pulse\" }", &["unknown variant", "pulse"]),
        ("gravity = [0.0, 0.0, 0.0]", "gravity = [0.0, 0.0]", &["gravity"]),
    ];
    for (from, to, needles) in cases {
        let message = error_of(&variant(from, to));
        for needle in needles.iter() {
            assert!(
                message.contains(needle),
                "replacing {from:?} by {to:?}: message {message:?} lacks {needle:?}"
            );
        }
    }
}

#[test]
fn dynamic_and_modal_settings_are_checked() {
    let dynamic = common::deck_text("cantilever-step.toml");
    for (from, to, needle) in [
        ("dt = 1e-3", "dt = 3.0", "analysis.dt"),
        ("rho_inf = 1.0", "rho_inf = 1.5", "analysis.rho_inf"),
        ("t_end = 2.0", "t_end = -2.0", "analysis.t_end"),
        (
            "t_end = 2.0",
            "t_end = 2.0\nload_steps = 3",
            "unknown field `load_steps`",
        ),
    ] {
        let message = error_of(&dynamic.replacen(from, to, 1));
        assert!(message.contains(needle), "{to}: {message}");
    }
    let modal = common::deck_text("cantilever-modes.toml");
    let message = error_of(&modal.replacen("about = \"reference\"", "about = \"loaded\"", 1));
    assert!(
        message.contains("analysis.about") && message.contains("\"static\""),
        "{message}"
    );
    let message = error_of(&modal.replacen("modes = 8", "modes = 0", 1));
    assert!(message.contains("analysis.modes"), "{message}");
}

/// JSON decks are accepted and mean the same as their TOML form.
#[test]
fn json_deck_is_equivalent() {
    let toml_deck = common::deck("rollup.toml");
    let json = serde_json::to_string(&toml_deck).expect("serialisable deck");
    let json_deck = Deck::parse(&json).expect("JSON deck parses");
    let a = common::run(&toml_deck);
    let b = common::run(&json_deck);
    assert_eq!(a.probes, b.probes);
    assert!(Deck::parse("{\"analysis\": {\"type\": \"static\"}, \"beem\": []}").is_err());
}
