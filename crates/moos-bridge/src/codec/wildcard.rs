//! The `sval` of wildcard (un)registrations (spec §7.3) and C++ `%g`-style interval text.

/// `AppPattern=<app>,VarPattern=<var>,Interval=<seconds>`: the payload of `'*'` and `'/'`.
#[derive(Debug, Clone, PartialEq)]
pub struct WildcardSpec {
    /// Pattern over the (last) writer's name: `*` any run, `?` one character.
    pub app_pattern: String,
    /// Pattern over variable names.
    pub var_pattern: String,
    /// Minimum interval between notifications, seconds.
    pub interval: f64,
}

impl WildcardSpec {
    /// A spec from its parts.
    pub fn new(
        app_pattern: impl Into<String>,
        var_pattern: impl Into<String>,
        interval: f64,
    ) -> Self {
        Self { app_pattern: app_pattern.into(), var_pattern: var_pattern.into(), interval }
    }

    /// The text libMOOS sends: fields in this order, interval in C++ default stream format.
    pub fn to_sval(&self) -> String {
        format!(
            "AppPattern={},VarPattern={},Interval={}",
            self.app_pattern,
            self.var_pattern,
            format_interval(self.interval)
        )
    }

    /// Parses the DB-side way (§7.3): tokens found by (case-sensitive) name at the start of a
    /// comma-separated field, any order, blanks around `=` and the value tolerated, a missing
    /// `Interval` is 0. `None` if a pattern is missing or the interval is not a number.
    pub fn parse(sval: &[u8]) -> Option<Self> {
        let text = std::str::from_utf8(sval).ok()?;
        let mut app = None;
        let mut var = None;
        let mut interval = 0.0;
        for field in text.split(',') {
            let Some((name, value)) = field.split_once('=') else {
                continue;
            };
            let value = value.trim_matches([' ', '\t']);
            match name.trim_matches([' ', '\t']) {
                "AppPattern" if app.is_none() => app = Some(value.to_string()),
                "VarPattern" if var.is_none() => var = Some(value.to_string()),
                "Interval" => interval = value.parse::<f64>().ok()?,
                _ => {}
            }
        }
        Some(Self { app_pattern: app?, var_pattern: var?, interval })
    }
}

/// Formats like a C++ `std::ostream` with default flags and precision 6 (`%g`): `0`, `0.5`,
/// `2.5`, `1e+06`, `1.23457e-05`.
pub fn format_interval(x: f64) -> String {
    mission_files::mbutils::format_g(x, 6)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interval_formatting_matches_cpp_default_stream() {
        for (x, want) in [
            (0.0, "0"),
            (0.5, "0.5"),
            (2.5, "2.5"),
            (1.0, "1"),
            (100.0, "100"),
            (123456.0, "123456"),
            (1234567.0, "1.23457e+06"),
            (0.0001, "0.0001"),
            (0.00001234567, "1.23457e-05"),
            (1.0 / 3.0, "0.333333"),
            (-2.5, "-2.5"),
            (999999.5, "1e+06"),
        ] {
            assert_eq!(format_interval(x), want, "for {x}");
        }
    }

    #[test]
    fn wildcard_sval_round_trip_and_lenient_parse() {
        let s = WildcardSpec::new("*", "NAV_*", 0.0);
        assert_eq!(s.to_sval(), "AppPattern=*,VarPattern=NAV_*,Interval=0");
        assert_eq!(WildcardSpec::parse(s.to_sval().as_bytes()), Some(s));
        let p = WildcardSpec::parse(b"VarPattern = X? , AppPattern=cap*").unwrap();
        assert_eq!(p, WildcardSpec::new("cap*", "X?", 0.0));
        assert_eq!(WildcardSpec::parse(b"AppPattern=*"), None);
    }
}
