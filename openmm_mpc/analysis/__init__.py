"""Analysis of coupled runs: profiles, reporters, correlation functions and liquid structure."""
