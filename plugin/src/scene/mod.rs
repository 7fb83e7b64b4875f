//! Scenes: RON format, glTF import.
