# finite-element tests (added with issue 4)
