"""The design atlas: which arm architectures admit an invariant, decoupled or balanced design."""
