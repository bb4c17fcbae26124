//! Fuzzes the harness's scene handling: TOML parsing, `--set` overrides and validation.
//! Input: scene text, optionally followed by a line `#SET path=value` per override.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let overrides: Vec<String> = text
        .lines()
        .filter_map(|l| l.strip_prefix("#SET ").map(str::to_string))
        .collect();
    let path = std::path::Path::new("fuzz.toml");
    if let Ok(loaded) = grasp_harness::scene::load_str(path, text, &overrides) {
        // A scene that validates must be usable by the sampler without panicking.
        let mut rng = grasp_harness::grasp::sampling::trial_rng(1, 0);
        let c = grasp_harness::grasp::sampling::sample_cylinder(&loaded.scene.cylinder, &mut rng);
        let _ = grasp_harness::grasp::seed::candidates(c.center, c.axis.into_inner(), &loaded.scene.sweep);
    }
});
