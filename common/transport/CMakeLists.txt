# placeholder: filled by [A]
