//! `parse_dh_json` on arbitrary text (non-UTF-8 inputs lossily converted); every
//! model that parses must give finite poses at q = 0.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = kinserve_fuzz::text_of(data);
    match kinserve::model::dh::parse_dh_json(&text) {
        Ok(model) => {
            if kinserve_fuzz::debug() {
                eprintln!("parsed: {} (dof {})", model.name, model.dof());
            }
            kinserve_fuzz::check_model(&model);
        }
        Err(e) => {
            if kinserve_fuzz::debug() {
                eprintln!("error: {e}");
            }
            assert!(!e.to_string().is_empty());
        }
    }
});
