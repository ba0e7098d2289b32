//! Vehicle dynamics (pure).
