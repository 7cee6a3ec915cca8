muitare_add_subfolders()
