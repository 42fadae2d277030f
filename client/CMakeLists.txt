# viab_client and viabctl (coming).
