"""Modal parameter estimation: pLSCF poles, stabilization, automatic selection, LSFD shapes."""
