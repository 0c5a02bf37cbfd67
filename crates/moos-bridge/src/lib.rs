//! The MOOS DB wire protocol (core-moos V10): codec, async client, MOOSDB server and tools.
