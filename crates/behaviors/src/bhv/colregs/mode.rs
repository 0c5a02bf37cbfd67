//! The COLREGs avoid modes and sub-modes of BHV_AvdColregsV22 (behaviors.md §4.3).
//!
//! The original keeps both as strings (`m_avoid_mode`, `m_avoid_submode`); here they are enums
//! whose [`as_str`](AvoidMode::as_str) is the original's text, which is what the behavior posts
//! (`COLREGS_AVOID_MODE`, `COLREGS_SUMMARY`, `COL22_AVOID_MODE`, the `$[AVD_MODE]` macros) and
//! what the `avoid_mode` / `avoid_submode` parameters read.

use std::fmt;

/// The avoid mode (`m_avoid_mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum AvoidMode {
    /// `none`: no contact in range.
    None,
    /// `cpa`: in range, no COLREGs rule applies; keep the CPA distance.
    Cpa,
    /// `headon`: Rule 14, both turn to starboard.
    HeadOn,
    /// `overtaking`: Rule 13, ownship overtakes the contact.
    Overtaking,
    /// `giveway`: Rule 16, ownship gives way in a crossing.
    GiveWay,
    /// `standon`: Rule 17, ownship stands on in a crossing.
    StandOn,
    /// `standon_ot`: ownship is being overtaken and stands on.
    StandOnOt,
    /// `complete`: the behavior has completed.
    Complete,
}

impl AvoidMode {
    /// Every mode, in the original's order.
    pub const ALL: [AvoidMode; 8] = [
        AvoidMode::None,
        AvoidMode::Cpa,
        AvoidMode::HeadOn,
        AvoidMode::Overtaking,
        AvoidMode::GiveWay,
        AvoidMode::StandOn,
        AvoidMode::StandOnOt,
        AvoidMode::Complete,
    ];

    /// The original's text of the mode.
    pub fn as_str(self) -> &'static str {
        match self {
            AvoidMode::None => "none",
            AvoidMode::Cpa => "cpa",
            AvoidMode::HeadOn => "headon",
            AvoidMode::Overtaking => "overtaking",
            AvoidMode::GiveWay => "giveway",
            AvoidMode::StandOn => "standon",
            AvoidMode::StandOnOt => "standon_ot",
            AvoidMode::Complete => "complete",
        }
    }

    /// The mode whose text is exactly `s`.
    pub fn parse(s: &str) -> Option<AvoidMode> {
        AvoidMode::ALL.into_iter().find(|m| m.as_str() == s)
    }

    /// `none` or `cpa`: no COLREGs rule holds yet, so every rule's check runs.
    pub fn is_open(self) -> bool {
        matches!(self, AvoidMode::None | AvoidMode::Cpa)
    }

    /// `standon` or `standon_ot`.
    pub fn is_standon(self) -> bool {
        matches!(self, AvoidMode::StandOn | AvoidMode::StandOnOt)
    }

    /// The modes whose function is the CPA function: `cpa`, `standon`, `standon_ot`.
    pub fn is_cpa_like(self) -> bool {
        matches!(self, AvoidMode::Cpa | AvoidMode::StandOn | AvoidMode::StandOnOt)
    }

    /// resetAvoidModes: whether `sub` may go with this mode. `standon_ot` and `complete` are
    /// never set through it.
    pub fn accepts(self, sub: AvoidSubmode) -> bool {
        use AvoidSubmode as S;
        match self {
            AvoidMode::GiveWay => matches!(sub, S::Stern | S::Bow | S::Neither | S::None),
            AvoidMode::Overtaking => matches!(sub, S::Port | S::Starboard | S::None),
            AvoidMode::StandOn => {
                matches!(sub, S::Bow | S::Stern | S::Unsure | S::Neither | S::None | S::InExtremis)
            }
            AvoidMode::HeadOn | AvoidMode::None | AvoidMode::Cpa => true,
            AvoidMode::StandOnOt | AvoidMode::Complete => false,
        }
    }

    /// The numeric mode index the behavior posts as `COLREGS_AVOID_IX` (`$[MODE_ID]`).
    pub fn index(self, sub: AvoidSubmode) -> u32 {
        use AvoidSubmode as S;
        match self {
            AvoidMode::Complete => 3,
            AvoidMode::HeadOn => 10,
            AvoidMode::GiveWay => match sub {
                S::Stern => 20,
                S::Bow => 22,
                S::BowMust => 25,
                _ => 0,
            },
            AvoidMode::StandOn => match sub {
                S::Stern => 30,
                S::InExtremis => 31,
                S::Bow => 32,
                S::UnsureStern => 34,
                S::UnsureBow => 36,
                S::Unsure => 38,
                S::Neither => 39,
                _ => 0,
            },
            AvoidMode::Overtaking => {
                if sub == S::Port {
                    43
                } else {
                    47
                }
            }
            AvoidMode::Cpa => 50,
            AvoidMode::None | AvoidMode::StandOnOt => 0,
        }
    }
}

impl fmt::Display for AvoidMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The avoid sub-mode (`m_avoid_submode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum AvoidSubmode {
    /// `none`.
    None,
    /// `cpa`.
    Cpa,
    /// `port`: pass with the contact to port (overtaking, stand-on when overtaken).
    Port,
    /// `starboard`: pass with the contact to starboard.
    Starboard,
    /// `stern`: cross the contact's stern.
    Stern,
    /// `bow`: cross the contact's bow.
    Bow,
    /// `bow_must`.
    BowMust,
    /// `neither`: stand-on, ownship is to port of the contact.
    Neither,
    /// `unsure`: stand-on, the contact's intent is not clear.
    Unsure,
    /// `unsure_bow`: stand-on, the contact probably crosses ownship's bow.
    UnsureBow,
    /// `unsure_stern`: stand-on, the contact probably crosses ownship's stern.
    UnsureStern,
    /// `inextremis`: stand-on, the CPA is inside the minimum utility distance.
    InExtremis,
    /// `complete`.
    Complete,
    /// `unknown`.
    Unknown,
}

impl AvoidSubmode {
    /// Every sub-mode, in the original's order.
    pub const ALL: [AvoidSubmode; 14] = [
        AvoidSubmode::None,
        AvoidSubmode::Cpa,
        AvoidSubmode::Port,
        AvoidSubmode::Starboard,
        AvoidSubmode::Stern,
        AvoidSubmode::Bow,
        AvoidSubmode::BowMust,
        AvoidSubmode::Neither,
        AvoidSubmode::Unsure,
        AvoidSubmode::UnsureBow,
        AvoidSubmode::UnsureStern,
        AvoidSubmode::InExtremis,
        AvoidSubmode::Complete,
        AvoidSubmode::Unknown,
    ];

    /// The original's text of the sub-mode.
    pub fn as_str(self) -> &'static str {
        match self {
            AvoidSubmode::None => "none",
            AvoidSubmode::Cpa => "cpa",
            AvoidSubmode::Port => "port",
            AvoidSubmode::Starboard => "starboard",
            AvoidSubmode::Stern => "stern",
            AvoidSubmode::Bow => "bow",
            AvoidSubmode::BowMust => "bow_must",
            AvoidSubmode::Neither => "neither",
            AvoidSubmode::Unsure => "unsure",
            AvoidSubmode::UnsureBow => "unsure_bow",
            AvoidSubmode::UnsureStern => "unsure_stern",
            AvoidSubmode::InExtremis => "inextremis",
            AvoidSubmode::Complete => "complete",
            AvoidSubmode::Unknown => "unknown",
        }
    }

    /// The sub-mode whose text is exactly `s`.
    pub fn parse(s: &str) -> Option<AvoidSubmode> {
        AvoidSubmode::ALL.into_iter().find(|m| m.as_str() == s)
    }
}

impl fmt::Display for AvoidSubmode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn issue_17_colregs_modes_post_their_moos_texts() {
        let modes: Vec<_> = AvoidMode::ALL.iter().map(|m| m.as_str()).collect();
        assert_eq!(
            modes,
            ["none", "cpa", "headon", "overtaking", "giveway", "standon", "standon_ot", "complete"]
        );
        let subs: Vec<_> = AvoidSubmode::ALL.iter().map(|m| m.as_str()).collect();
        assert_eq!(
            subs,
            [
                "none",
                "cpa",
                "port",
                "starboard",
                "stern",
                "bow",
                "bow_must",
                "neither",
                "unsure",
                "unsure_bow",
                "unsure_stern",
                "inextremis",
                "complete",
                "unknown"
            ]
        );
        for m in AvoidMode::ALL {
            assert_eq!(AvoidMode::parse(m.as_str()), Some(m));
            assert_eq!(m.to_string(), m.as_str());
        }
        for s in AvoidSubmode::ALL {
            assert_eq!(AvoidSubmode::parse(s.as_str()), Some(s));
        }
        // Exact text only, as the original's string compare.
        assert_eq!(AvoidMode::parse("HeadOn"), None);
        assert_eq!(AvoidSubmode::parse("Bow"), None);
    }

    #[test]
    fn issue_17_colregs_mode_index_and_accepted_submodes() {
        use AvoidMode as M;
        use AvoidSubmode as S;
        assert_eq!(M::Complete.index(S::None), 3);
        assert_eq!(M::HeadOn.index(S::None), 10);
        assert_eq!(M::GiveWay.index(S::Stern), 20);
        assert_eq!(M::GiveWay.index(S::Bow), 22);
        assert_eq!(M::GiveWay.index(S::BowMust), 25);
        assert_eq!(M::GiveWay.index(S::None), 0);
        let standon = [
            (S::Stern, 30),
            (S::InExtremis, 31),
            (S::Bow, 32),
            (S::UnsureStern, 34),
            (S::UnsureBow, 36),
            (S::Unsure, 38),
            (S::Neither, 39),
            (S::None, 0),
        ];
        for (s, ix) in standon {
            assert_eq!(M::StandOn.index(s), ix, "{s}");
        }
        assert_eq!(M::Overtaking.index(S::Port), 43);
        assert_eq!(M::Overtaking.index(S::Starboard), 47);
        assert_eq!(M::Cpa.index(S::None), 50);
        assert_eq!(M::None.index(S::None), 0);
        assert_eq!(M::StandOnOt.index(S::InExtremis), 0);

        assert!(M::GiveWay.accepts(S::Neither) && !M::GiveWay.accepts(S::Port));
        assert!(M::Overtaking.accepts(S::Starboard) && !M::Overtaking.accepts(S::Bow));
        assert!(M::StandOn.accepts(S::InExtremis) && !M::StandOn.accepts(S::UnsureBow));
        assert!(M::Cpa.accepts(S::Unknown) && M::HeadOn.accepts(S::Cpa));
        assert!(!M::StandOnOt.accepts(S::None) && !M::Complete.accepts(S::None));
    }
}
