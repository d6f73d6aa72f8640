# placeholder: the studio app arrives with the studio issue
