"""Operations on code grids: the edit operations' table (ops) and pose completion from the pose
bank of real code steps."""
