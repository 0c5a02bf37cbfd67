//! The MBUtils helpers under the names the helm and the behaviors call them by. Every rule lives
//! once, in [`mission_files::mbutils`] (the MOOS vocabulary of the workspace); this module only
//! names them.

pub(crate) use mission_files::mbutils::{
    bite_str_x as bite, double_to_string as fixed, double_to_string_x as compact, is_alnum_with,
    is_number, parse_number, set_boolean_on_string as parse_bool,
    split_outside_quotes as split_quoted, tok_string_parse as tok_value,
};
