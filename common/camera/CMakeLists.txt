# placeholder: filled by the room that owns common/camera
