"""Wave absorption zones."""
