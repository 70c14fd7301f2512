//! `parse_urdf` on arbitrary text (non-UTF-8 inputs lossily converted); every model
//! that parses must give finite poses at q = 0.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = kinserve_fuzz::text_of(data);
    match kinserve::model::urdf::parse_urdf(&text) {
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
            // Every error has a message (it is what the API answers with).
            assert!(!e.to_string().is_empty());
        }
    }
});
