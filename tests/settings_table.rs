//! One home per default: the scene sections that have defaults ([sweep], [ik], [robustness],
//! [outcome], [physics]) keep them in their `Default` impls, and every other place is
//! checked against those.
//!
//! Guards that `scenes/default.toml` writes exactly the defaults, and that the tables of
//! `docs/settings.md` (every field, its default, the shipped scenes' other values and its
//! field doc) are the ones this test generates from the code. After changing a default, a
//! field doc or a shipped scene, regenerate with
//! `GRASP_BLESS=1 cargo test --release --test settings_table`.

mod common;
use common::*;

use grasp_harness::grasp::seed::SweepParams;
use grasp_harness::robot::ik::IkParams;
use grasp_harness::scene::{self, LoadedScene};
use grasp_harness::sim::robust::RobustConfig;
use grasp_harness::sim::settings::PhysicsSettings;
use grasp_harness::sim::simulate::Thresholds;

/// The shipped scenes, the default first.
const SCENES: [&str; 4] = ["default", "lying", "free-axis", "ur5e-2f85"];

/// A section with defaults: its name, the source file and struct that document its fields,
/// its defaults and how to read it from a scene, all as TOML.
struct Section {
    name: &'static str,
    file: &'static str,
    type_name: &'static str,
    defaults: toml::Table,
    of: fn(&LoadedScene) -> toml::Table,
}

fn table<T: serde::Serialize>(v: &T) -> toml::Table {
    toml::Table::try_from(v).expect("a section serialises to a TOML table")
}

fn sections() -> Vec<Section> {
    vec![
        Section {
            name: "sweep",
            file: "src/grasp/seed.rs",
            type_name: "SweepParams",
            defaults: table(&SweepParams::default()),
            of: |s| table(&s.sweep),
        },
        Section {
            name: "ik",
            file: "src/robot/ik.rs",
            type_name: "IkParams",
            defaults: table(&IkParams::default()),
            of: |s| table(&s.ik),
        },
        Section {
            name: "robustness",
            file: "src/sim/robust.rs",
            type_name: "RobustConfig",
            defaults: table(&RobustConfig::default()),
            of: |s| table(&s.robustness),
        },
        Section {
            name: "outcome",
            file: "src/sim/simulate.rs",
            type_name: "Thresholds",
            defaults: table(&Thresholds::default()),
            of: |s| table(&s.outcome),
        },
        Section {
            name: "physics",
            file: "src/sim/settings.rs",
            type_name: "PhysicsSettings",
            defaults: table(&PhysicsSettings::default()),
            of: |s| table(&s.physics),
        },
    ]
}

fn load(name: &str) -> LoadedScene {
    scene::load(&scene(&format!("{name}.toml")), &[]).expect("shipped scene loads")
}

/// The fields of `pub struct type_name` in `file`, in order, each with its `///` doc on one
/// line (intra-doc links shown as code).
fn field_docs(file: &str, type_name: &str) -> Vec<(String, String)> {
    let text = std::fs::read_to_string(repo().join(file)).expect("source file");
    let start = text
        .find(&format!("pub struct {type_name} {{"))
        .unwrap_or_else(|| panic!("{type_name} in {file}"));
    let mut out = Vec::new();
    let mut doc: Vec<&str> = Vec::new();
    for line in text[start..].lines().skip(1) {
        let l = line.trim();
        if l == "}" {
            break;
        }
        if let Some(d) = l.strip_prefix("///") {
            doc.push(d.trim());
        } else if let Some(rest) = l.strip_prefix("pub ") {
            let field = rest.split(':').next().expect("field name").trim();
            let text = doc.join(" ").replace("[`", "`").replace("`]", "`");
            out.push((field.to_string(), text));
            doc.clear();
        }
    }
    out
}

/// A TOML value as the table shows it.
fn shown(v: &toml::Value) -> String {
    format!("`{v}`")
}

/// The Markdown table of one section: field, default, each other shipped scene's value
/// where it differs, and the field's doc.
fn section_table(s: &Section, scenes: &[(&str, LoadedScene)]) -> String {
    let others = &scenes[1..];
    let mut t = format!("### `[{}]`\n\n| field | default |", s.name);
    for (name, _) in others {
        t.push_str(&format!(" {name} |"));
    }
    t.push_str(" what it is |\n| --- | --- |");
    t.push_str(&" --- |".repeat(others.len()));
    t.push_str(" --- |\n");
    let values: Vec<toml::Table> = others.iter().map(|(_, l)| (s.of)(l)).collect();
    for (field, doc) in field_docs(s.file, s.type_name) {
        let default = s.defaults.get(&field);
        let default = default.map_or("(none)".to_string(), shown);
        t.push_str(&format!("| `{field}` | {default} |"));
        for v in &values {
            let differs = v.get(&field) != s.defaults.get(&field);
            let cell = match v.get(&field) {
                Some(x) if differs => shown(x),
                _ => String::new(),
            };
            t.push_str(&format!(" {cell} |"));
        }
        t.push_str(&format!(" {doc} |\n"));
    }
    t
}

const BEGIN: &str = "<!-- begin: generated by tests/settings_table.rs -->";
const END: &str = "<!-- end: generated by tests/settings_table.rs -->";

#[test]
fn the_default_scene_writes_the_defaults() {
    let default = load("default");
    for s in sections() {
        let written = (s.of)(&default);
        for (field, v) in &s.defaults {
            assert_eq!(
                written.get(field),
                Some(v),
                "scenes/default.toml [{}] {field} differs from {}::default()",
                s.name,
                s.type_name
            );
        }
        assert_eq!(written.len(), s.defaults.len(), "[{}] fields", s.name);
    }
}

#[test]
fn every_documented_field_has_a_default() {
    for s in sections() {
        let fields: Vec<String> = field_docs(s.file, s.type_name)
            .into_iter()
            .map(|(f, doc)| {
                assert!(!doc.is_empty(), "{}.{f} has no doc", s.name);
                f
            })
            .collect();
        let mut want: Vec<&String> = s.defaults.keys().collect();
        let mut got: Vec<&String> = fields.iter().collect();
        want.sort();
        got.sort();
        assert_eq!(got, want, "[{}]: documented fields vs defaults", s.name);
    }
}

#[test]
fn docs_settings_md_shows_the_defaults_and_the_shipped_scenes() {
    let scenes: Vec<(&str, LoadedScene)> = SCENES.iter().map(|n| (*n, load(n))).collect();
    let mut generated = String::new();
    for s in sections() {
        generated.push('\n');
        generated.push_str(&section_table(&s, &scenes));
    }
    let path = repo().join("docs/settings.md");
    let text = std::fs::read_to_string(&path).expect("docs/settings.md");
    let (a, b) = (
        text.find(BEGIN).expect("begin marker") + BEGIN.len(),
        text.find(END).expect("end marker"),
    );
    let now = format!("{generated}\n");
    if std::env::var("GRASP_BLESS").is_ok_and(|v| v == "1") {
        let new = format!("{}{now}{}", &text[..a], &text[b..]);
        std::fs::write(&path, new).expect("write docs/settings.md");
        eprintln!("BLESSED: {} rewritten", path.display());
        return;
    }
    assert!(
        text[a..b] == now,
        "docs/settings.md is out of date with the code and the shipped scenes: \
         GRASP_BLESS=1 cargo test --release --test settings_table"
    );
}
