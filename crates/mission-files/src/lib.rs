//! MOOS mission files: `.moos` and `.bhv` parsing and nsplug expansion, with precise locations.
