"""The 2-DOF friction-coupled drum-brake squeal model (Teoh, Ripin, Abdul Hamid 2013)."""
