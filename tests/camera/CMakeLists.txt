# placeholder: filled by the room that owns tests/camera
