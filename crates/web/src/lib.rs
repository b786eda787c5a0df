//! `hexaglide serve`: the controller as a web service (see `docs/web.md`). Under construction.
